#include "sole_contact.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace gaitsweep::sim {
namespace {

constexpr int kPerCorner = 3;  // anchor x, anchor z (NaN before the first update), sliding (0/1)

const SimTK::Vector& anchorsOf(const SimTK::GeneralForceSubsystem& forces, const SimTK::State& state,
                               SimTK::DiscreteVariableIndex index) {
  return SimTK::Value<SimTK::Vector>::downcast(forces.getDiscreteVariable(state, index)).get();
}

}  // namespace

AnchoredSoleContact::AnchoredSoleContact(const SimTK::SimbodyMatterSubsystem& matter,
                                         const SimTK::GeneralForceSubsystem& forces, std::vector<ContactFoot> feet,
                                         const ContactOptions& options)
    : matter_(matter), forces_(forces), feet_(std::move(feet)), o_(options), stiffness_(options.stiffness / 2.0) {
  for (const ContactFoot& f : feet_) corners_ += static_cast<int>(f.corners.size());
}

template <class Visit>
void AnchoredSoleContact::forEachCorner(const SimTK::State& state, Visit&& visit) const {
  const SimTK::Vector& anchors = anchorsOf(forces_, state, anchors_);
  int i = 0;
  for (std::size_t f = 0; f < feet_.size(); ++f) {
    const SimTK::MobilizedBody& body = matter_.getMobilizedBody(feet_[f].body);
    for (const SimTK::Vec3& station : feet_[f].corners) {
      visit(static_cast<int>(f), i, body, station, corner(state, body, station, &anchors[kPerCorner * i]));
      ++i;
    }
  }
}

void AnchoredSoleContact::realizeTopology(SimTK::State& state) const {
  SimTK::Vector initial(kPerCorner * corners_, 0.0);
  for (int i = 0; i < corners_; ++i) initial[kPerCorner * i] = initial[kPerCorner * i + 1] = SimTK::NaN;
  anchors_ = forces_.allocateDiscreteVariable(state, SimTK::Stage::Dynamics, new SimTK::Value<SimTK::Vector>(initial));
  if (o_.track_energy) work_ = forces_.allocateZ(state, SimTK::Vector(1, 0.0));
}

AnchoredSoleContact::Corner AnchoredSoleContact::corner(const SimTK::State& state, const SimTK::MobilizedBody& body,
                                                         const SimTK::Vec3& station, const double* anchor) const {
  Corner c;
  const SimTK::Vec3 p = body.findStationLocationInGround(state, station);
  c.point = p;
  const double depth = -p[1];
  if (depth <= 0.0) {  // in the air: no force, and re-anchored where it is (it lands there)
    c.anchor = {p[0], p[2], 0.0};
    return c;
  }
  const SimTK::Vec3 v = body.findStationVelocityInGround(state, station);
  c.velocity = v;
  const double normal = std::max(0.0, stiffness_ * depth * (1.0 + o_.dissipation * -v[1]));
  const bool fresh = std::isnan(anchor[0]);  // only before the first update: anchored where it is
  const double ax = fresh ? p[0] : anchor[0], az = fresh ? p[2] : anchor[1];
  const bool sliding = !fresh && anchor[2] > 0.5;
  const double sx = p[0] - ax, sz = p[2] - az;
  double fx = -o_.friction_stiffness * sx - o_.friction_damping * v[0];
  double fz = -o_.friction_stiffness * sz - o_.friction_damping * v[2];
  const double trial = std::hypot(fx, fz);
  const double limit = (sliding ? o_.mu_dynamic : o_.mu_static) * normal;
  const bool slides = trial > limit;
  if (slides && trial > 0.0) {
    fx *= limit / trial;
    fz *= limit / trial;
  }
  c.force = SimTK::Vec3(fx, normal, fz);
  // Stored: the compressed corner, and the spring up to the force it can carry.
  const double spring = std::min(o_.friction_stiffness * std::hypot(sx, sz), limit);
  c.energy = 0.5 * stiffness_ * depth * depth + 0.5 * spring * spring / o_.friction_stiffness;
  // A sliding corner drags its anchor until the spring alone carries mu_d N: the stretch is
  // shortened along itself, never lengthened (a stretch still below that, when the damper is
  // what exceeds the limit, is kept), so an update never stores energy that no work paid for.
  const double stretch = std::hypot(sx, sz), reach = o_.mu_dynamic * normal / o_.friction_stiffness;
  const double keep = slides && stretch > reach ? reach / stretch : 1.0;
  c.anchor = {p[0] - keep * sx, p[2] - keep * sz, slides ? 1.0 : 0.0};
  return c;
}

void AnchoredSoleContact::calcForce(const SimTK::State& state, SimTK::Vector_<SimTK::SpatialVec>& body_forces,
                                    SimTK::Vector_<SimTK::Vec3>&, SimTK::Vector&) const {
  forEachCorner(state, [&](int, int, const SimTK::MobilizedBody& body, const SimTK::Vec3& station, const Corner& c) {
    if (c.force != SimTK::Vec3(0.0)) body.applyForceToBodyPoint(state, station, c.force, body_forces);
  });
}

void AnchoredSoleContact::updateAnchors(SimTK::State& state) const {
  matter_.getSystem().realize(state, SimTK::Stage::Velocity);
  SimTK::Vector update(kPerCorner * corners_);
  forEachCorner(state, [&](int, int i, const SimTK::MobilizedBody&, const SimTK::Vec3&, const Corner& c) {
    for (int k = 0; k < kPerCorner; ++k) update[kPerCorner * i + k] = c.anchor[static_cast<std::size_t>(k)];
  });
  SimTK::Value<SimTK::Vector>::updDowncast(forces_.updDiscreteVariable(state, anchors_)).upd() = update;
}

namespace {

/// Moves the anchors every `period`: between updates the forces are a smooth function of
/// the continuous state, whatever steps the integrator takes.
class AnchorUpdate : public SimTK::PeriodicEventHandler {
 public:
  AnchorUpdate(const AnchoredSoleContact& contact, double period)
      : SimTK::PeriodicEventHandler(period), contact_(contact) {}
  void handleEvent(SimTK::State& state, SimTK::Real, bool&) const override { contact_.updateAnchors(state); }

 private:
  const AnchoredSoleContact& contact_;
};

}  // namespace

void AnchoredSoleContact::addAnchorUpdates(SimTK::MultibodySystem& system, double period) const {
  system.addEventHandler(new AnchorUpdate(*this, period));  // the system owns it
}

SimTK::Real AnchoredSoleContact::calcPotentialEnergy(const SimTK::State& state) const {
  double energy = 0.0;
  forEachCorner(state, [&](int, int, const SimTK::MobilizedBody&, const SimTK::Vec3&, const Corner& c) { energy += c.energy; });
  return energy;
}

double AnchoredSoleContact::contactPower(const SimTK::State& state) const {
  double power = 0.0;
  forEachCorner(state,
                [&](int, int, const SimTK::MobilizedBody&, const SimTK::Vec3&, const Corner& c) { power += ~c.force * c.velocity; });
  return power;
}

void AnchoredSoleContact::realizeAcceleration(const SimTK::State& state) const {
  if (o_.track_energy) forces_.updZDot(state)[work_] = contactPower(state);
}

SimTK::Vec3 AnchoredSoleContact::footLoad(const SimTK::State& state, int f) const {
  SimTK::Vec3 load(0.0);
  forEachCorner(state, [&](int foot, int, const SimTK::MobilizedBody&, const SimTK::Vec3&, const Corner& c) {
    if (foot != f) return;
    load[0] += c.force[0];
    load[1] += c.force[1];
    load[2] += c.point[0] * c.force[1] - c.point[1] * c.force[0];
  });
  return load;
}

double AnchoredSoleContact::dissipatedEnergy(const SimTK::State& state) const {
  if (!o_.track_energy) return std::numeric_limits<double>::quiet_NaN();
  return -forces_.getZ(state)[work_] - calcPotentialEnergy(state);
}

}  // namespace gaitsweep::sim
