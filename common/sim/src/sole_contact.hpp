#pragma once
/// \file
/// Sole–ground contact with anchored (elastic, spring-to-anchor) friction, a Simbody custom force.
///
/// Each corner of a foot's sole box that is below the ground (y < 0) gets
///   - a normal force N = k d (1 + c ḋ) ≥ 0 (d: penetration; the brick penalty law of
///     Simbody's compliant contact, with the two surfaces' stiffness in series), and
///   - a tangential force from a spring and a damper to an anchor point on the ground,
///     f = −k_t (p − a) − c_t v, limited to μ_s N while the corner sticks and μ_d N while it
///     slides. A sliding corner drags its anchor along, so that its spring carries at most
///     μ_d N; it sticks again when the trial force falls to μ_d N or below.
///
/// A sticking foot is held by a spring, not by a steep regularized friction curve μ N v / v_t
/// (which can hold a load only by creeping): the stiffness the integrator sees is k_t and c_t
/// instead of μ N / v_t, which lets an explicit integrator take most control periods in one
/// step. What still limits the step is the damping the feet need (c_t and the normal c): a
/// light foot rocking on stiff soles, with the ankle's rate term sampled at 1 kHz, chatters
/// without it.
///
/// The anchors and the sliding flags are discrete variables, updated by a periodic event
/// (every `period`, 1 ms by default, with the controller's tick): between updates the forces are a smooth
/// function of the continuous state, so the physics does not depend on the integrator's steps
/// and converges as its accuracy tightens. Within one period a sliding corner's force stays at
/// its limit; a corner in the air is re-anchored where it is at each update, so it lands
/// within one period's travel of its anchor.

#include <array>
#include <vector>

#include <Simbody.h>

#include "gaitsweep/sim/options.hpp"

namespace gaitsweep::sim {

/// One foot: its body and the corners of its sole box in the body frame.
struct ContactFoot {
  SimTK::MobilizedBodyIndex body;
  std::vector<SimTK::Vec3> corners;
};

/// The force of every foot's corners (Force::Custom takes ownership of it).
class AnchoredSoleContact : public SimTK::Force::Custom::Implementation {
 public:
  /// With the contact options' stiffness per surface (the two surfaces in series: k / 2 per
  /// corner), damping, friction coefficients and anchor spring (friction_update_s is the
  /// caller's: addAnchorUpdates), and track_energy.
  AnchoredSoleContact(const SimTK::SimbodyMatterSubsystem& matter, const SimTK::GeneralForceSubsystem& forces,
                      std::vector<ContactFoot> feet, const ContactOptions& options);

  void calcForce(const SimTK::State& state, SimTK::Vector_<SimTK::SpatialVec>& body_forces,
                 SimTK::Vector_<SimTK::Vec3>& particle_forces, SimTK::Vector& mobility_forces) const override;
  /// The elastic energy stored in the compressed corners and in the friction springs (up to
  /// the force each can carry).
  SimTK::Real calcPotentialEnergy(const SimTK::State& state) const override;
  void realizeTopology(SimTK::State& state) const override;
  void realizeAcceleration(const SimTK::State& state) const override;

  /// Re-anchors every corner from the state (realized here to Velocity): sliding corners
  /// follow, corners in the air move their anchor to where they are.
  void updateAnchors(SimTK::State& state) const;
  /// Adds the periodic event that calls updateAnchors to `system` (before its realizeTopology).
  void addAnchorUpdates(SimTK::MultibodySystem& system, double period) const;

  /// The ground's force on foot `f` (x, y) and its moment about the world origin (Simbody z),
  /// at a state realized to Velocity.
  SimTK::Vec3 footLoad(const SimTK::State& state, int f) const;
  /// Energy the contact has taken from the bodies (its negative work since the start, less
  /// what it stores now), up to a constant: what it stored at the start. Differences between
  /// two states are the energy taken between them. Within an update period a clamped force is
  /// not the gradient of the stored energy, so the split between stored and taken is exact
  /// only at the updates (their sum, the work, always is). Needs track_energy.
  double dissipatedEnergy(const SimTK::State& state) const;

 private:
  /// One corner at a state realized to Velocity: its ground force (world frame) and where it
  /// acts, the elastic energy it stores, and its anchor after an update (x, z, sliding).
  struct Corner {
    SimTK::Vec3 force{0.0}, point{0.0}, velocity{0.0};  //!< velocity: zero in the air
    double energy = 0.0;
    std::array<double, 3> anchor{};
  };
  Corner corner(const SimTK::State& state, const SimTK::MobilizedBody& body, const SimTK::Vec3& station,
                const double* anchor) const;
  /// Calls visit(foot index, body, station, corner) for every corner, in order.
  template <class Visit>
  void forEachCorner(const SimTK::State& state, Visit&& visit) const;
  double contactPower(const SimTK::State& state) const;

  const SimTK::SimbodyMatterSubsystem& matter_;
  const SimTK::GeneralForceSubsystem& forces_;
  std::vector<ContactFoot> feet_;
  ContactOptions o_;
  double stiffness_;  //!< N/m per corner, the two surfaces in series
  int corners_ = 0;
  mutable SimTK::DiscreteVariableIndex anchors_;
  mutable SimTK::ZIndex work_;
};

}  // namespace gaitsweep::sim
