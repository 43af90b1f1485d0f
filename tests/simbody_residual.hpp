#pragma once
// The equations of motion of Simbody's model of the URDF as a check of our inverse dynamics:
// the residual M u̇ + c − gravity − contacts − τ of a state, its accelerations, torques and
// contact wrenches (zero when they are consistent).

#include <string>

#include "gaitsweep/model/dynamics.hpp"
#include "gaitsweep/sim/simbody_biped.hpp"

namespace gaitsweep::testing {

struct Residual {
  SimTK::Vector with_tau;     //!< M u̇ + c − gravity − contacts − τ: zero if we are right
  SimTK::Vector without_tau;  //!< M u̇ + c − gravity − contacts: the τ Simbody needs
};

/// `d` holds our kinematics of (q, v, a) (base state, swing sole point) and the torques and
/// wrenches to check (d.tau, d.wrench_stance, d.wrench_swing).
template <typename Vec>
Residual simbodyResidual(const sim::SimbodyBiped& sim, const model::Model& m, const model::Data& d, const Vec& q,
                         const Vec& v, const Vec& a) {
  SimTK::State state = sim.system().getDefaultState();
  const int b = model::body::kBase;
  sim.setBase(state, Eigen::Vector3d(d.p[b].x(), d.p[b].y(), d.theta[b]),
              Eigen::Vector3d(d.v[b].x(), d.v[b].y(), d.omega[b]));
  for (int j = 0; j < 6; ++j) sim.setJoint(state, m.joint_names[j], q[j], v[j]);
  sim.system().realize(state, SimTK::Stage::Velocity);

  SimTK::Vector udot(state.getNU(), 0.0);
  const int ub = sim.base().getFirstUIndex(state);
  udot[ub] = -d.alpha[b];
  udot[ub + 1] = d.a[b].x();
  udot[ub + 2] = d.a[b].y();
  SimTK::Vector tau(state.getNU(), 0.0);
  for (int j = 0; j < 6; ++j) {
    const SimTK::MobilizedBody& pin = sim.joint(m.joint_names[j]);
    const double s = sim.pinSign(m.joint_names[j]);
    udot[pin.getFirstUIndex(state)] = s * a[j];
    tau[pin.getFirstUIndex(state)] = s * d.tau[j];
  }

  SimTK::Vector_<SimTK::SpatialVec> forces = sim.gravity().getBodyForces(state);
  const auto applyWrench = [&](const std::string& link, const model::WrenchT<double>& w, const model::Vec2& point) {
    const SimTK::MobilizedBody& body = sim.link(link);
    const SimTK::Vec3 station = body.findStationAtGroundPoint(state, sim::SimbodyBiped::toSim(point.x(), point.y()));
    body.applyForceToBodyPoint(state, station, sim::SimbodyBiped::toSim(w.force.x(), w.force.y()), forces);
    body.applyBodyTorque(state, SimTK::Vec3(0, 0, -w.moment), forces);
  };
  applyWrench(m.bodies[model::body::kStanceFoot].link, d.wrench_stance, model::Vec2::Zero());
  applyWrench(m.bodies[model::body::kSwingFoot].link, d.wrench_swing, d.swing_ref);

  Residual r;
  sim.matter().calcResidualForceIgnoringConstraints(state, tau, forces, udot, r.with_tau);
  sim.matter().calcResidualForceIgnoringConstraints(state, SimTK::Vector(), forces, udot, r.without_tau);
  return r;
}

}  // namespace gaitsweep::testing
