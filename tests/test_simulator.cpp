// Physics checks of the Simbody simulator the rollouts run on: a pendulum's period against
// the closed form, contact-free flight (energy and the centre of mass's parabola), and a drop
// onto the ground whose energy ledger (kinetic + gravity + contact potential + dissipated)
// balances, with the ground reactions and centres of pressure where they must be.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gaitsweep/sim/simbody_biped.hpp"
#include "test_helpers.hpp"

namespace gaitsweep {
namespace sim {
// For the parameterized tests' names in CTest: the model's config name.
void PrintTo(ContactModel model, std::ostream* out) { *out << contactModelName(model); }
}  // namespace sim
namespace {

std::string fmt(double value) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3e", value);
  return buf;
}

std::unique_ptr<SimTK::Integrator> rkm(const SimTK::System& system, double accuracy,
                                       double max_step_s) {
  sim::RolloutOptions o;
  o.integrator = sim::Integrator::kRungeKuttaMerson;
  o.accuracy = accuracy;
  o.max_step_s = max_step_s;
  return sim::makeIntegrator(system, o);
}

// ---------------------------------------------------------------------------------------
// 1. A single pin pendulum: period from the closed form.

TEST(Simulator, PendulumPeriodMatchesClosedForm) {
  const double mass = 4.0, d = 0.2, i_central = 0.05, g = 9.81, theta0 = 0.01;
  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter(system);
  SimTK::GeneralForceSubsystem forces(system);
  SimTK::Force::Gravity gravity(forces, matter, -SimTK::YAxis, g);
  const SimTK::Vec3 com(0, -d, 0);
  const SimTK::Inertia central(SimTK::Vec3(i_central, 0.002, i_central));
  SimTK::Body::Rigid body(SimTK::MassProperties(mass, com, central.shiftFromMassCenter(com, mass)));
  SimTK::MobilizedBody::Pin pin(matter.Ground(), SimTK::Transform(), body, SimTK::Transform());
  system.realizeTopology();

  SimTK::State state = system.getDefaultState();
  pin.setOneQ(state, 0, theta0);
  pin.setOneU(state, 0, 0.0);
  system.realize(state, SimTK::Stage::Velocity);
  const double e0 = system.calcEnergy(state);
  // Oscillation energy, the scale the drift is measured against.
  const double e_osc = mass * g * d * (1.0 - std::cos(theta0));

  const double i_o = i_central + mass * d * d;
  const double t0 = 2.0 * SimTK::Pi * std::sqrt(i_o / (mass * g * d));
  // Finite amplitude: T = T0 (1 + θ0²/16 + ...), 6e-6 relative at 0.01 rad.
  const double t_amp = t0 * (1.0 + theta0 * theta0 / 16.0);

  const std::unique_ptr<SimTK::Integrator> integ = rkm(system, 1e-8, 1e-3);
  SimTK::TimeStepper stepper(system, *integ);
  stepper.initialize(state);

  // Downward zero crossings (q̇ < 0), located by cubic Hermite interpolation on (q, q̇).
  std::vector<double> crossings;
  const double h = 1e-3, end = 6.0 * t0;
  double t_prev = 0.0, q_prev = theta0, u_prev = 0.0, max_de = 0.0;
  for (double t = h; t <= end + 0.5 * h; t += h) {
    stepper.stepTo(t);
    const SimTK::State& s = integ->getState();
    const double q = pin.getOneQ(s, 0), u = pin.getOneU(s, 0);
    max_de = std::max(max_de, std::abs(system.calcEnergy(s) - e0));
    if (q_prev > 0.0 && q <= 0.0) {
      const double dt = s.getTime() - t_prev;
      // Hermite basis on τ ∈ [0, 1]; Newton on p(τ) = 0 from the linear guess.
      double tau = q_prev / (q_prev - q);
      for (int it = 0; it < 20; ++it) {
        const double t2 = tau * tau, t3 = t2 * tau;
        const double p = (2 * t3 - 3 * t2 + 1) * q_prev + (t3 - 2 * t2 + tau) * dt * u_prev +
                         (-2 * t3 + 3 * t2) * q + (t3 - t2) * dt * u;
        const double dp = (6 * t2 - 6 * tau) * q_prev + (3 * t2 - 4 * tau + 1) * dt * u_prev +
                          (-6 * t2 + 6 * tau) * q + (3 * t2 - 2 * tau) * dt * u;
        tau -= p / dp;
      }
      crossings.push_back(t_prev + tau * dt);
    }
    t_prev = s.getTime();
    q_prev = q;
    u_prev = u;
  }
  ASSERT_GE(crossings.size(), 5u);
  const double period = (crossings.back() - crossings.front()) / double(crossings.size() - 1);
  const double rel_err = std::abs(period - t0) / t0;
  const double rel_err_amp = std::abs(period - t_amp) / t_amp;
  RecordProperty("period_s", fmt(period));
  RecordProperty("period_closed_form_s", fmt(t0));
  RecordProperty("period_rel_error", fmt(rel_err));
  RecordProperty("period_rel_error_amplitude_corrected", fmt(rel_err_amp));
  RecordProperty("energy_drift_J", fmt(max_de));
  RecordProperty("energy_drift_over_oscillation_energy", fmt(max_de / e_osc));
  // Small-angle formula: off by the amplitude term only (6e-6).
  EXPECT_LT(rel_err, 1e-4);
  // With the amplitude term, what remains is integration and interpolation error
  // (measured 4e-11).
  EXPECT_LT(rel_err_amp, 1e-6);
  // Oscillation energy 3.9e-4 J; RKM at 1e-8 drifts 2e-15 J (the recipe: ~1e-13 J).
  EXPECT_LT(max_de, 1e-6 * e_osc);
}

// ---------------------------------------------------------------------------------------
// 2. The whole robot in flight, no contact, zero torques.

TEST(Simulator, FlightConservesEnergyAndCentreOfMassIsParabola) {
  const model::Model& m = testing::defaultRobot();
  const sim::SimbodyBiped sim(m.urdf_text, m.gravity);
  const SimTK::MultibodySystem& system = sim.system();
  std::mt19937_64 rng(20260101);
  std::uniform_real_distribution<double> sym(-1.0, 1.0);

  double worst_rel_de = 0.0, worst_com = 0.0;
  for (int trial = 0; trial < 2; ++trial) {
    const testing::RandomState x = testing::randomState(m, rng);
    SimTK::State state = system.getDefaultState();
    sim.setBase(state, Eigen::Vector3d(0.3 * sym(rng), 2.0, 0.3 * sym(rng)),
                Eigen::Vector3d(sym(rng), 2.0 * sym(rng), 2.0 * sym(rng)));
    for (int j = 0; j < 6; ++j) sim.setJoint(state, m.joint_names[j], x.q[j], x.v[j]);
    system.realize(state, SimTK::Stage::Velocity);
    const double e0 = system.calcEnergy(state);
    const SimTK::Vec3 c0 = sim.matter().calcSystemMassCenterLocationInGround(state);
    const SimTK::Vec3 v0 = sim.matter().calcSystemMassCenterVelocityInGround(state);

    const std::unique_ptr<SimTK::Integrator> integ = rkm(system, 1e-7, 1e-3);
    SimTK::TimeStepper stepper(system, *integ);
    stepper.initialize(state);
    for (int k = 1; k <= 100; ++k) {
      stepper.stepTo(0.01 * k);
      const SimTK::State& s = integ->getState();
      const double t = s.getTime();
      worst_rel_de = std::max(worst_rel_de, std::abs(system.calcEnergy(s) - e0) / std::abs(e0));
      const SimTK::Vec3 c = sim.matter().calcSystemMassCenterLocationInGround(s);
      const SimTK::Vec3 expect(c0[0] + v0[0] * t, c0[1] + v0[1] * t - 0.5 * m.gravity * t * t,
                               c0[2] + v0[2] * t);
      worst_com = std::max(worst_com, (c - expect).norm());
    }
    EXPECT_NEAR(integ->getState().getTime(), 1.0, 1e-12);
  }
  RecordProperty("energy_drift_rel", fmt(worst_rel_de));
  RecordProperty("com_parabola_error_m", fmt(worst_com));
  // RKM at 1e-7: measured 2e-12 relative and 2e-12 m (the recipe at 1e-6: 3e-10, 9e-10 m).
  EXPECT_LT(worst_rel_de, 1e-6);
  EXPECT_LT(worst_com, 1e-6);
}

// ---------------------------------------------------------------------------------------
// 3–4. Drops onto the ground with brick soles, for both contact models.

struct DropResult {
  double mass = 0.0;              //!< kg
  double e0 = 0.0;                //!< J
  double worst_ledger_rel = 0.0;  //!< max |E + dissipated − E0| / E0
  double worst_energy_rel = 0.0;  //!< max |E − E0| / E0 (no dissipated term)
  double dissipated = 0.0;        //!< J, at the end
  double min_sole_height = 0.0;   //!< m, at the start
  double first_touch_s = -1.0;    //!< s, first sample with a foot loaded
  double max_fz = 0.0;            //!< N, summed over the feet
  double late_mean_fz = 0.0;      //!< N, Σ fz averaged over the last `window` s
  double end_speed = 0.0;         //!< m/s, |v| of the centre of mass at the end
  // Newton–Euler over the whole drop, the reactions' impulses against the momentum change:
  double impulse_x_err = 0.0;     //!< |∫Σfx dt − ΔP_x| / (M g T)
  double impulse_z_err = 0.0;     //!< |∫Σfz dt − M g T − ΔP_y| / (M g T)
  double angular_err = 0.0;       //!< |∫(Σ moment + gravity's) dt − ΔH| / (M g T · 0.22 m)
  double impulse_z = 0.0;         //!< N·s, ∫Σfz dt
  int cop_samples = 0;            //!< foot-samples with fz > 1 N
  double worst_cop_outside = -std::numeric_limits<double>::infinity();  //!< m, > 0: outside the sole
  double wall_s = 0.0;
};

/// The robot upright (joints at 0), soles 5 cm above the ground, dropped for `duration` with
/// zero control force; with `rigid`, every joint is locked (the robot is one rigid body that
/// can stand), else the joints are free (the robot folds). Sampled every `dt`.
DropResult drop(const sim::ContactOptions& contact, double duration, bool rigid, double dt,
                double window = 0.1) {
  const model::Model& m = testing::defaultRobot();
  const sim::SimbodyBiped sim(m.urdf_text, m.gravity, contact);
  const SimTK::MultibodySystem& system = sim.system();
  const SimTK::SimbodyMatterSubsystem& matter = sim.matter();
  EXPECT_EQ(sim.feet().size(), 2u);
  DropResult r;

  SimTK::State state = system.getDefaultState();
  const double z_guess = 1.0;
  sim.setBase(state, Eigen::Vector3d(0, z_guess, 0), Eigen::Vector3d::Zero());
  for (int j = 0; j < 6; ++j) sim.setJoint(state, m.joint_names[j], 0.0, 0.0);
  if (rigid)
    for (int j = 0; j < 6; ++j) sim.joint(m.joint_names[j]).lock(state);
  system.realize(state, SimTK::Stage::Position);
  double lowest = std::numeric_limits<double>::infinity();
  for (const std::string& foot : sim.feet())
    for (const SimTK::Vec3& p : sim.soleCorners(state, foot)) lowest = std::min(lowest, p[1]);
  sim.setBase(state, Eigen::Vector3d(0, z_guess + 0.05 - lowest, 0), Eigen::Vector3d::Zero());
  system.realize(state, SimTK::Stage::Position);
  r.min_sole_height = std::numeric_limits<double>::infinity();
  for (const std::string& foot : sim.feet())
    for (const SimTK::Vec3& p : sim.soleCorners(state, foot))
      r.min_sole_height = std::min(r.min_sole_height, p[1]);

  system.realize(state, SimTK::Stage::Dynamics);
  r.mass = matter.calcSystemMass(state);
  r.e0 = system.calcEnergy(state);
  const double d0 = sim.dissipatedEnergy(state);
  const SimTK::SpatialVec h0 = matter.calcSystemMomentumAboutGroundOrigin(state);

  // Trapezoid sums of the external impulses: Σfx, Σfz, and the moment about the origin of
  // the reactions plus gravity (Simbody z = robot −y, so the reactions' is −moment).
  const auto loads = [&](const SimTK::State& s, double& fx, double& fz, double& mz) {
    fx = fz = 0.0;
    mz = -r.mass * m.gravity * matter.calcSystemMassCenterLocationInGround(s)[0];
    for (const std::string& foot : sim.feet()) {
      const sim::GroundReaction g = sim.reaction(s, foot);
      fx += g.fx;
      fz += g.fz;
      mz -= g.moment;
    }
  };
  double fx_prev = 0, fz_prev = 0, mz_prev = 0, ix = 0, iz = 0, iang = 0, late = 0;
  loads(state, fx_prev, fz_prev, mz_prev);

  const auto start = std::chrono::steady_clock::now();
  const std::unique_ptr<SimTK::Integrator> integ = rkm(system, 1e-5, 1e-3);
  SimTK::TimeStepper stepper(system, *integ);
  stepper.initialize(state);
  const int samples = static_cast<int>(std::lround(duration / dt));
  const int late_from = samples - static_cast<int>(std::lround(window / dt));
  for (int k = 1; k <= samples; ++k) {
    stepper.stepTo(dt * k);
    const SimTK::State& s = integ->getState();
    system.realize(s, SimTK::Stage::Dynamics);
    const double e = system.calcEnergy(s);
    const double dissipated = sim.dissipatedEnergy(s) - d0;
    r.worst_ledger_rel = std::max(r.worst_ledger_rel, std::abs(e + dissipated - r.e0) / std::abs(r.e0));
    r.worst_energy_rel = std::max(r.worst_energy_rel, std::abs(e - r.e0) / std::abs(r.e0));
    r.dissipated = dissipated;

    double fx, fz, mz;
    loads(s, fx, fz, mz);
    ix += 0.5 * dt * (fx + fx_prev);
    iz += 0.5 * dt * (fz + fz_prev);
    iang += 0.5 * dt * (mz + mz_prev);
    if (k > late_from) late += 0.5 * dt * (fz + fz_prev);
    fx_prev = fx;
    fz_prev = fz;
    mz_prev = mz;
    r.max_fz = std::max(r.max_fz, fz);
    if (fz > 0.0 && r.first_touch_s < 0.0) r.first_touch_s = s.getTime();

    for (const std::string& foot : sim.feet()) {
      const sim::GroundReaction g = sim.reaction(s, foot);
      if (g.fz <= 1.0) continue;  // the CoP of a grazing touch is ill-conditioned
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (const SimTK::Vec3& p : sim.soleCorners(s, foot)) {
        lo = std::min(lo, p[0]);
        hi = std::max(hi, p[0]);
      }
      const double cop = g.cop();
      r.worst_cop_outside = std::max(r.worst_cop_outside, std::max(lo - cop, cop - hi));
      ++r.cop_samples;
    }
  }
  const SimTK::State& s = integ->getState();
  EXPECT_NEAR(s.getTime(), duration, 1e-9);
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  const SimTK::SpatialVec h1 = matter.calcSystemMomentumAboutGroundOrigin(s);
  const double scale = r.mass * m.gravity * duration;
  r.impulse_z = iz;
  r.impulse_x_err = std::abs(ix - (h1[1][0] - h0[1][0])) / scale;
  r.impulse_z_err = std::abs(iz - scale - (h1[1][1] - h0[1][1])) / scale;
  r.angular_err = std::abs(iang - (h1[0][2] - h0[0][2])) / (scale * 0.22);
  r.late_mean_fz = late / window;
  r.end_speed = matter.calcSystemMassCenterVelocityInGround(s).norm();
  return r;
}

void record(const DropResult& r) {
  const auto p = [](const char* key, double value) { ::testing::Test::RecordProperty(key, fmt(value)); };
  p("E0_J", r.e0);
  p("ledger_rel_error", r.worst_ledger_rel);
  p("energy_change_rel", r.worst_energy_rel);
  p("dissipated_J", r.dissipated);
  p("start_sole_height_m", r.min_sole_height);
  p("first_touch_s", r.first_touch_s);
  p("fz_max_N", r.max_fz);
  p("fz_mean_late_window_N", r.late_mean_fz);
  p("end_com_speed_m_per_s", r.end_speed);
  p("weight_N", r.mass * testing::defaultRobot().gravity);
  p("impulse_z_Ns", r.impulse_z);
  p("impulse_x_rel_error", r.impulse_x_err);
  p("impulse_z_rel_error", r.impulse_z_err);
  p("angular_impulse_rel_error", r.angular_err);
  ::testing::Test::RecordProperty("cop_samples", std::to_string(r.cop_samples));
  p("cop_worst_outside_sole_m", r.worst_cop_outside);
  p("wall_s", r.wall_s);
}

// The free fall to touchdown takes sqrt(2 · 0.05 / g) = 0.10 s.
constexpr double kTouchdown = 0.101;

/// Both contact models, each tracking the energy it takes.
class Drop : public ::testing::TestWithParam<sim::ContactModel> {
 protected:
  sim::ContactOptions contact() const {
    sim::ContactOptions c;
    c.model = GetParam();
    c.track_energy = true;
    return c;
  }
};

TEST_P(Drop, EnergyLedgerBalances) {
  // Zero torques, free joints: the robot lands and folds.
  const DropResult r = drop(contact(), 0.5, false, 2e-4);
  record(r);
  EXPECT_NEAR(r.min_sole_height, 0.05, 1e-12);
  EXPECT_NEAR(r.first_touch_s, kTouchdown, 2e-3);
  // Measured 1e-7 (limp) and 1.7e-6 (rigid) at accuracy 1e-5; the recipe's 3.3e-6.
  EXPECT_LT(r.worst_ledger_rel, 1e-4);
  // Contact happened and dissipated: far more than the ledger's error.
  EXPECT_GT(r.dissipated, 0.0);
  EXPECT_GT(r.worst_energy_rel, 100.0 * r.worst_ledger_rel);
  // The reactions' impulses are the momentum change (Newton–Euler on the whole robot);
  // trapezoid sums at 0.2 ms of 13 kN impacts: measured 1e-5 to 3e-5.
  EXPECT_GT(r.impulse_z, 0.0);
  EXPECT_LT(r.impulse_x_err, 1e-3);
  EXPECT_LT(r.impulse_z_err, 1e-3);
  EXPECT_LT(r.angular_err, 1e-3);
  EXPECT_GT(r.cop_samples, 50);
  // The CoP is taken on the ground plane, the forces act at the corners, up to 3 mm deep at
  // the 13 kN impact: a tangential force there moves it by depth × fx / fz (anchored friction
  // holds the landing feet with up to mu_s N; measured 1.2e-4 m, stribeck's 2e-6 m).
  EXPECT_LT(r.worst_cop_outside, GetParam() == sim::ContactModel::kStribeck ? 1e-4 : 3e-4);
}

TEST_P(Drop, RigidRobotComesToBearItsWeightOnTheSoles) {
  // Joints locked: one rigid body that can stand on its flat feet (the CoM is 1 mm ahead of
  // the ankles, inside the soles).
  const DropResult r = drop(contact(), 1.0, true, 2e-4, 0.6);
  record(r);
  EXPECT_NEAR(r.first_touch_s, kTouchdown, 2e-3);
  EXPECT_LT(r.worst_ledger_rel, 1e-4);
  EXPECT_GT(r.dissipated, 0.0);
  EXPECT_LT(r.impulse_x_err, 1e-3);
  EXPECT_LT(r.impulse_z_err, 1e-3);
  EXPECT_LT(r.angular_err, 1e-3);
  // After settling the feet carry the robot: over the last 0.6 s the mean Σfz is its weight
  // up to ΔP_y / 0.6 s of the still-rocking body (measured 1.7 % low; end CoM speed 1 cm/s).
  const double weight = r.mass * testing::defaultRobot().gravity;
  EXPECT_GT(r.late_mean_fz, 0.0);
  EXPECT_NEAR(r.late_mean_fz, weight, 0.1 * weight);
  // The centre of pressure stays within each sole's extent (the brick's corners; measured
  // inside by 2 µm at the worst, when the body rocks on a heel or toe edge).
  EXPECT_GT(r.cop_samples, 500);
  EXPECT_LT(r.worst_cop_outside, 1e-4);
}

TEST_P(Drop, ElasticFrictionlessDropDissipatesNothing) {
  sim::ContactOptions c = contact();
  c.dissipation = 0.0;
  c.mu_static = c.mu_dynamic = c.mu_viscous = 0.0;
  const DropResult r = drop(c, 0.3, false, 2e-4);
  record(r);
  EXPECT_GT(r.max_fz, 0.0);  // it did touch
  // Stribeck integrates the dissipation itself (exactly 0 here); anchored takes the contact's
  // work less what the corners store, so its figure is the integrator's error on that work
  // (measured 2e-8 of E0).
  EXPECT_LT(std::abs(r.dissipated), (GetParam() == sim::ContactModel::kStribeck ? 1e-9 : 1e-6) * r.e0);
  // Without a dissipated term, gravity + kinetic + contact potential alone is conserved
  // (measured 6e-8; with c = 1 it falls by 5 %).
  EXPECT_LT(r.worst_energy_rel, 1e-4);
  // Frictionless: no horizontal impulse, P_x constant up to the integrator's error
  // (measured 3e-10).
  EXPECT_LT(r.impulse_x_err, 1e-8);
  EXPECT_LT(r.impulse_z_err, 1e-3);
  EXPECT_LT(r.angular_err, 1e-3);
}

INSTANTIATE_TEST_SUITE_P(Contact, Drop, ::testing::Values(sim::ContactModel::kStribeck, sim::ContactModel::kAnchored),
                         [](const ::testing::TestParamInfo<sim::ContactModel>& info) {
                           return std::string(sim::contactModelName(info.param));
                         });

// ---------------------------------------------------------------------------------------
// 5. Friction: the robot, its joints locked, stands on the ground and is pushed sideways at
// its feet (so that it cannot tip) with a fraction of its weight.

struct PushResult {
  double travel = 0.0;        //!< m, the soles' x travel during the push
  double late_speed = 0.0;    //!< m/s, the soles' mean x speed over the push's second half
  double friction_ratio = 0.0;  //!< |Σ fx| / Σ fz over the push's second half
};

PushResult push(sim::ContactModel model, double fraction, double duration, double mu_static = 0.8,
               double mu_dynamic = 0.6) {
  const model::Model& m = testing::defaultRobot();
  sim::ContactOptions contact;
  contact.model = model;
  contact.mu_static = mu_static;
  contact.mu_dynamic = mu_dynamic;
  const sim::SimbodyBiped sim(m.urdf_text, m.gravity, contact);
  const SimTK::MultibodySystem& system = sim.system();
  SimTK::State state = system.getDefaultState();
  for (int j = 0; j < 6; ++j) {
    sim.setJoint(state, m.joint_names[j], 0.0, 0.0);
    sim.joint(m.joint_names[j]).lock(state);
  }
  // Soles 0.2 mm into the ground: about the sink under the robot's weight.
  sim.setBase(state, Eigen::Vector3d(0, 1.0, 0), Eigen::Vector3d::Zero());
  system.realize(state, SimTK::Stage::Position);
  double lowest = std::numeric_limits<double>::infinity();
  for (const std::string& foot : sim.feet())
    for (const SimTK::Vec3& p : sim.soleCorners(state, foot)) lowest = std::min(lowest, p[1]);
  sim.setBase(state, Eigen::Vector3d(0, 1.0 - lowest - 2e-4, 0), Eigen::Vector3d::Zero());

  const std::unique_ptr<SimTK::Integrator> integ = rkm(system, 1e-5, 1e-3);
  SimTK::TimeStepper stepper(system, *integ);
  stepper.initialize(state);
  const double settle = 0.5;
  stepper.stepTo(settle);  // stand still first
  SimTK::State s = stepper.getState();
  const double force = fraction * m.total_mass * m.gravity / static_cast<double>(sim.feet().size());
  system.realize(s, SimTK::Stage::Position);
  for (const std::string& foot : sim.feet()) {
    // At the middle of the sole's bottom (its 4 lowest corners), so that the push tips nothing.
    std::vector<SimTK::Vec3> corners = sim.soleCorners(s, foot);
    std::sort(corners.begin(), corners.end(), [](const SimTK::Vec3& a, const SimTK::Vec3& b) { return a[1] < b[1]; });
    const SimTK::Vec3 sole = 0.25 * (corners[0] + corners[1] + corners[2] + corners[3]);
    const SimTK::Vec3 arm = sole - sim.link(foot).getBodyOriginLocation(s);
    const SimTK::Vec3 f(force, 0, 0);
    sim.control().setOneBodyForce(s, sim.link(foot), SimTK::SpatialVec(arm % f, f));
  }
  stepper.initialize(s);
  // The soles' mean x (the robot is rigid: one number for both feet).
  const auto soles = [&](const SimTK::State& at) {
    double x = 0.0;
    for (const std::string& foot : sim.feet())
      for (const SimTK::Vec3& p : sim.soleCorners(at, foot)) x += p[0] / (8.0 * static_cast<double>(sim.feet().size()));
    return x;
  };
  const double x0 = soles(stepper.getState());
  stepper.stepTo(settle + duration / 2);
  const double x_half = soles(stepper.getState());
  double fx = 0.0, fz = 0.0;
  const int samples = 100;
  for (int k = 1; k <= samples; ++k) {
    stepper.stepTo(settle + duration / 2 + k * duration / 2 / samples);
    system.realize(stepper.getState(), SimTK::Stage::Dynamics);
    for (const std::string& foot : sim.feet()) {
      const sim::GroundReaction g = sim.reaction(stepper.getState(), foot);
      fx += g.fx;
      fz += g.fz;
    }
  }
  PushResult r;
  const double x1 = soles(stepper.getState());
  r.travel = x1 - x0;
  r.late_speed = (x1 - x_half) / (duration / 2);
  r.friction_ratio = std::abs(fx) / fz;
  return r;
}

TEST(Friction, AnchoredSolesHoldAPushBelowStaticFrictionWhereRegularizedOnesCreep) {
  // 30 % of the weight, below mu_s = 0.8 and mu_d = 0.6: a real sole sticks. The anchored
  // springs give k_t per corner (8 corners: 0.3 W / 8e5 N/m = 0.17 mm); the regularized
  // friction can only resist by sliding, at about v_t F / (mu N) = 1.5 cm/s.
  const PushResult anchored = push(sim::ContactModel::kAnchored, 0.3, 1.0);
  const PushResult stribeck = push(sim::ContactModel::kStribeck, 0.3, 1.0);
  RecordProperty("anchored_travel_m", fmt(anchored.travel));
  RecordProperty("stribeck_travel_m", fmt(stribeck.travel));
  RecordProperty("stribeck_late_speed_m_per_s", fmt(stribeck.late_speed));
  EXPECT_GT(anchored.travel, 1e-4);  // the springs deflect (0.17 mm expected, 0.26 mm measured)
  EXPECT_LT(anchored.travel, 5e-4);
  EXPECT_LT(std::abs(anchored.late_speed), 5e-4);  // measured 1.3e-4: the stiff body still rocks
  EXPECT_NEAR(anchored.friction_ratio, 0.3, 0.01);  // the ground holds the push
  EXPECT_GT(stribeck.travel, 5e-3);
  EXPECT_GT(stribeck.late_speed, 5e-3);
}

TEST(Friction, AnchoredSolesSlideUnderAPushBeyondStaticFrictionAtTheDynamicCoefficient) {
  // With mu_s = 0.35 and mu_d = 0.3, a backward push of 0.4 W breaks the feet loose; they
  // slide with the friction force at mu_d of the load, so the robot accelerates at
  // (0.4 - 0.3) g (backwards, so that it leans onto its toes, the sole's long side).
  const PushResult r = push(sim::ContactModel::kAnchored, -0.4, 0.4, 0.35, 0.3);
  RecordProperty("travel_m", fmt(r.travel));
  RecordProperty("friction_ratio", fmt(r.friction_ratio));
  EXPECT_NEAR(r.friction_ratio, 0.3, 0.005);
  const double g = testing::defaultRobot().gravity, expected = -0.5 * 0.1 * g * 0.4 * 0.4;
  EXPECT_NEAR(r.travel, expected, 0.05 * std::abs(expected));
}

}  // namespace
}  // namespace gaitsweep
