#pragma once
/// \file
/// A Simbody multibody model built directly from a URDF (independently of gaitsweep::model),
/// used to check our dynamics and, with sole–ground contact and a control force, to walk
/// rollouts.
///
/// Frames: the robot's sagittal x–z plane maps onto Simbody's x–y plane, gravity along −y.
/// The map C: (x, y, z)_robot → (x, z, −y)_simbody is a proper rotation, so a pitch θ about
/// robot +y is a rotation −θ about Simbody +z. The root link is mobilized by
/// MobilizedBody::Planar (q = rotZ, x, y) relative to Ground; every URDF joint is a Pin.
///
/// With ContactOptions, the ground is the half-space y < 0 and each foot's `<collision>` box
/// touches it at its corners (heel and toe), so the centre of pressure can reach the sole's
/// edges. Model `stribeck`: the box is a Simbody Brick in its own contact clique, and
/// Simbody's brick–half-space penalty model with regularized friction acts at each
/// penetrating corner. Model `anchored`: the same normal law, with friction from a spring to
/// an anchor per corner (a custom force, sole_contact.hpp). A Force::DiscreteForces holds the
/// controller's joint torques.

#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#ifdef NDEBUG
#error "Simbody's headers need NDEBUG undefined (Debian's SimTKcommon is built without it): use gaitsweep_use_simbody()"
#endif
#include <Simbody.h>

#include "gaitsweep/sim/options.hpp"

namespace gaitsweep::sim {

class AnchoredSoleContact;

/// The ground's force on one foot, in the robot's sagittal plane.
struct GroundReaction {
  double fx = 0.0, fz = 0.0;  //!< N
  double moment = 0.0;        //!< N·m about the world origin, robot +y
  /// Centre of pressure on the ground, world x (NaN when fz is not positive).
  double cop() const { return fz > 0.0 ? -moment / fz : std::numeric_limits<double>::quiet_NaN(); }
};

/// The integrator `options` name, with its accuracy and a step bound (max_step_s, or the
/// controller's hold period when 0).
std::unique_ptr<SimTK::Integrator> makeIntegrator(const SimTK::System& system, const RolloutOptions& options);

class SimbodyBiped {
 public:
  /// Throws std::invalid_argument when the URDF does not parse or a joint is not a
  /// revolute joint about ±y.
  SimbodyBiped(const std::string& urdf_text, double gravity);
  /// With sole–ground contact (every leaf link with a `<collision>` box is a foot) and a
  /// control force. Throws std::invalid_argument when no foot has a box.
  SimbodyBiped(const std::string& urdf_text, double gravity, const ContactOptions& contact);

  SimbodyBiped(const SimbodyBiped&) = delete;
  SimbodyBiped& operator=(const SimbodyBiped&) = delete;

  const SimTK::MultibodySystem& system() const { return system_; }
  SimTK::MultibodySystem& system() { return system_; }
  const SimTK::SimbodyMatterSubsystem& matter() const { return matter_; }
  const SimTK::Force::Gravity& gravity() const { return gravity_; }

  /// The mobilized body of a URDF link.
  const SimTK::MobilizedBody& link(const std::string& name) const;
  /// The root (base) link's Planar mobilizer.
  const SimTK::MobilizedBody::Planar& base() const { return base_; }
  /// The Pin mobilizer of a URDF joint (its child link's body).
  const SimTK::MobilizedBody& joint(const std::string& name) const;
  /// Factor from the robot's joint coordinate to the Pin angle (−1 for axis +y, +1 for −y).
  double pinSign(const std::string& joint_name) const;

  /// The feet (leaf links with a collision box), by link name; empty without contact.
  const std::vector<std::string>& feet() const { return feet_; }
  /// The 8 corners of a foot's sole box, in Ground (a state realized to Position).
  std::vector<SimTK::Vec3> soleCorners(const SimTK::State& state, const std::string& foot) const;
  /// Links that are not feet: their origins must stay above the ground.
  std::vector<std::string> nonFootLinks() const;
  /// Energy the contact has taken from the robot, at a state realized to Velocity: use the
  /// difference between two states (the anchored model's figure has a constant offset, the
  /// energy its corners stored at the start; NaN without ContactOptions::track_energy).
  double dissipatedEnergy(const SimTK::State& state) const;
  /// The control force (joint torques, held between control ticks); needs contact.
  const SimTK::Force::DiscreteForces& control() const { return *control_; }
  /// The ground's force on `foot` at a state realized to Dynamics; needs contact.
  GroundReaction reaction(const SimTK::State& state, const std::string& foot) const;

  /// Robot-frame vector (x, z) in the sagittal plane as a Simbody vector.
  static SimTK::Vec3 toSim(double x, double z) { return SimTK::Vec3(x, z, 0.0); }
  /// Robot (x, y, z) as a Simbody vector.
  static SimTK::Vec3 toSim3(double x, double y, double z) { return SimTK::Vec3(x, z, -y); }

  /// Sets the base pose and rate: origin (x, z), pitch θ about robot +y, and their rates.
  void setBase(SimTK::State& state, const Eigen::Vector3d& pose_xztheta,
               const Eigen::Vector3d& rate_xztheta) const;
  /// Sets one joint's robot-convention angle and rate.
  void setJoint(SimTK::State& state, const std::string& name, double q, double qd) const;
  /// Base (x, z, pitch) and rates, robot convention.
  Eigen::Vector3d basePose(const SimTK::State& state) const;
  Eigen::Vector3d baseRate(const SimTK::State& state) const;
  /// A joint's robot-convention angle and rate.
  double jointAngle(const SimTK::State& state, const std::string& name) const;
  double jointRate(const SimTK::State& state, const std::string& name) const;
  /// A link origin's robot (x, z) in the world.
  Eigen::Vector2d linkOrigin(const SimTK::State& state, const std::string& link) const;

 private:
  SimTK::MultibodySystem system_;
  SimTK::SimbodyMatterSubsystem matter_;
  SimTK::GeneralForceSubsystem forces_;
  SimTK::Force::Gravity gravity_;
  SimTK::MobilizedBody::Planar base_;
  std::map<std::string, SimTK::MobilizedBodyIndex> links_;
  std::map<std::string, SimTK::MobilizedBodyIndex> joints_;
  std::map<std::string, double> pin_sign_;
  std::vector<std::string> feet_;
  std::map<std::string, std::pair<SimTK::Transform, SimTK::Vec3>> boxes_;  //!< link → (pose, half lengths)
  std::optional<SimTK::ContactTrackerSubsystem> tracker_;
  std::optional<SimTK::CompliantContactSubsystem> contact_;
  std::optional<SimTK::Force::DiscreteForces> control_;
  const AnchoredSoleContact* anchored_ = nullptr;  //!< owned by its Force::Custom (anchored model)
  std::map<std::string, int> anchored_foot_;      //!< foot → its index in anchored_
  SimTK::ContactSurfaceIndex ground_surface_;
  std::map<std::string, SimTK::MobilizedBodyIndex> foot_bodies_;

  void build(const std::string& urdf_text);
  void addContact(const ContactOptions& options);
};

}  // namespace gaitsweep::sim
