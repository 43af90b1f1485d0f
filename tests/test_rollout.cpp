// The rollout engine: Simbody with compliant sole contact walks the library's gaits under the
// paper's controller, and its verdict separates walking from falling.

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include <gtest/gtest.h>

#include "gaitsweep/gait/solver.hpp"
#include "gaitsweep/sim/rollout.hpp"
#include "test_helpers.hpp"

namespace gaitsweep {
namespace {

/// Optimal gaits, solved once per test program.
const Eigen::VectorXd& optimalGait(double ks, double kt, gait::Cost cost) {
  static std::map<std::tuple<double, double, int>, Eigen::VectorXd> cache;
  const auto key = std::make_tuple(ks, kt, static_cast<int>(cost));
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  static const testing::GaitFixture f;
  const gait::GaitProblem problem(f.m, f.traj, f.cyclic, f.options, gait::Task{ks, kt}, cost);
  const gait::SolveResult r = gait::solve(problem, f.start, 1);
  EXPECT_TRUE(r.converged()) << gait::statusName(r.status);
  return cache.emplace(key, r.x).first->second;
}

sim::PlannedGait plan(double ks, double kt, gait::Cost cost) {
  static const testing::GaitFixture f;
  const gait::GaitProblem problem(f.m, f.traj, f.cyclic, f.options, gait::Task{ks, kt}, cost);
  return sim::planGait(problem, optimalGait(ks, kt, cost));
}

std::string describe(const sim::RolloutResult& r) {
  std::ostringstream s;
  s << (r.walked ? "walked" : "failed") << " cause=" << sim::causeName(r.cause) << " fell_at=" << r.fell_at_s
    << " pitch=" << r.metrics.max_pitch_error << " x=" << r.metrics.max_base_x_error
    << " z=" << r.metrics.max_base_height_error << " slip=" << r.metrics.max_slip
    << " td=" << r.metrics.max_touchdown_error << " cop_rms=" << r.metrics.cop_rms
    << " cop_max=" << r.metrics.cop_max << " tau=" << r.metrics.max_torque_ratio
    << " sat=" << r.metrics.saturated_fraction << " rtf=" << r.metrics.realtime_factor;
  return s.str();
}

TEST(Rollout, AnOptimalGaitWalksTenSteps) {
  const sim::PlannedGait g = plan(0.4, 0.8, gait::Cost::kVelocity);
  sim::RolloutOptions o;
  const sim::RolloutResult r = sim::rollout(testing::defaultRobot(), g, o, {true});
  RecordProperty("metrics", describe(r));
  std::printf("%s\n", describe(r).c_str());
  EXPECT_TRUE(r.walked) << describe(r);
  EXPECT_FALSE(r.fell);
  EXPECT_EQ(r.cause, sim::Cause::kNone);
  EXPECT_NEAR(r.simulated_s, 10 * 0.8, 1e-9);
  // It follows the plan closely (measured: pitch 0.005 rad, slip 2 mm, touchdown 4 mm, CoP 4 mm rms).
  EXPECT_LT(r.metrics.max_pitch_error, 0.05);
  EXPECT_LT(r.metrics.max_slip, 0.01);
  EXPECT_LT(r.metrics.max_touchdown_error, 0.02);
  EXPECT_LT(r.metrics.cop_rms, 0.02);
  EXPECT_GT(r.metrics.cop_rms, 0.0);
  EXPECT_LT(r.metrics.max_torque_ratio, 1.2);
  EXPECT_GT(r.metrics.realtime_factor, 0.0);
  // The log: one row per control tick, both legs' forces carrying the weight.
  ASSERT_GE(r.log.size(), 8000u);
  EXPECT_LE(r.log.size(), 8002u);
  double mean_fz = 0.0;
  for (const sim::LogRow& row : r.log) mean_fz += (row.fz[0] + row.fz[1]) / r.log.size();
  const model::Model& m = testing::defaultRobot();
  EXPECT_NEAR(mean_fz, m.total_mass * m.gravity, 0.05 * m.total_mass * m.gravity);
  std::ostringstream csv;
  sim::writeRolloutLog(csv, m, r.log);
  EXPECT_EQ(csv.str().rfind("t_s,step,q_plan_", 0), 0u);
}

TEST(Rollout, ATorqueCostOptimumWalksToo) {
  // (0.4 m, 0.5 s) torque fell at 4.8 s when its optimum was feasible only at the knots.
  const sim::RolloutResult r = sim::rollout(testing::defaultRobot(), plan(0.4, 0.5, gait::Cost::kTorque), {});
  RecordProperty("metrics", describe(r));
  EXPECT_TRUE(r.walked) << describe(r);
}

TEST(Rollout, AShortStrideTorqueOptimumLandsEarlyAndASofterFrontAnkleAbsorbsIt) {
  // Its swing foot is within 0.5 mm of the ground for the last 35 ms of single support and
  // lands early; at full gains the impact rings in the front ankle's rate term and saturates
  // it. With the planned footholds as the anchor that was a failure (the pitch error grew
  // step by step); anchored at the stance foot it walks, but the soft ankle still keeps it
  // five times closer to the plan.
  const sim::PlannedGait g = plan(0.1714, 0.906, gait::Cost::kTorque);
  sim::RolloutOptions stiff;
  stiff.controller.touchdown_ankle_gain = 1.0;
  sim::RolloutOptions stiff_at_plan = stiff;
  stiff_at_plan.controller.anchor = sim::Anchor::kPlan;
  const sim::RolloutResult r0 = sim::rollout(testing::defaultRobot(), g, stiff_at_plan);
  const sim::RolloutResult r1 = sim::rollout(testing::defaultRobot(), g, stiff);
  const sim::RolloutResult r2 = sim::rollout(testing::defaultRobot(), g, {});
  RecordProperty("full_gains_anchor_plan", describe(r0));
  RecordProperty("full_gains", describe(r1));
  RecordProperty("default", describe(r2));
  std::printf("full gains, plan anchor: %s\nfull gains:              %s\ndefault:                 %s\n",
              describe(r0).c_str(), describe(r1).c_str(), describe(r2).c_str());
  EXPECT_FALSE(r0.walked) << describe(r0);
  EXPECT_TRUE(r2.walked) << describe(r2);
  EXPECT_LT(r2.metrics.max_pitch_error, 0.5 * r1.metrics.max_pitch_error);
  EXPECT_LT(r2.metrics.saturated_fraction, 0.5 * r1.metrics.saturated_fraction);
}

TEST(Rollout, ALongQuickTorqueOptimumWalksWhenEachStepIsAnchoredAtItsStanceFoot) {
  // Measured on Simbody's regularized (stribeck) friction with c = 1, where the swing foot
  // strikes about 25 ms early, bounces and lands a few mm off its foothold. Anchored at the
  // planned footholds, the base is then pulled against the legs towards where it would be had
  // the foot landed exactly, and the error grows from step to step until the robot falls in
  // pitch (measured: 3, 9, 22, 88 mm at the starts of steps 1-4, a fall at 3.8 s). Anchored at
  // the stance foot, each step starts from where it stands.
  const sim::PlannedGait g = plan(0.9143, 0.616, gait::Cost::kTorque);
  sim::RolloutOptions regularized;
  regularized.contact.model = sim::ContactModel::kStribeck;
  regularized.contact.dissipation = 1.0;
  sim::RolloutOptions planned = regularized;
  planned.controller.anchor = sim::Anchor::kPlan;
  const sim::RolloutResult at_plan = sim::rollout(testing::defaultRobot(), g, planned);
  const sim::RolloutResult at_foot = sim::rollout(testing::defaultRobot(), g, regularized);
  RecordProperty("anchor_plan", describe(at_plan));
  RecordProperty("anchor_stance_foot", describe(at_foot));
  std::printf("anchor plan:        %s\nanchor stance foot: %s\n", describe(at_plan).c_str(), describe(at_foot).c_str());
  EXPECT_TRUE(at_plan.fell) << describe(at_plan);
  EXPECT_EQ(at_plan.cause, sim::Cause::kPitch);
  EXPECT_TRUE(at_foot.walked) << describe(at_foot);
  EXPECT_LT(at_foot.metrics.max_pitch_error, 0.05);
  EXPECT_LT(at_foot.metrics.max_touchdown_error, 0.02);
  // The front foot's placement error is counted over the whole double support, so the few mm
  // it slides after the bounce are in it (measured: 5.1 mm; at the touchdown instant alone
  // it was 1.1 mm).
  EXPECT_GT(at_foot.metrics.max_touchdown_error, 0.003);
  // The default sole (anchored friction, c = 2) holds the landing foot where it strikes: anchored
  // at the stance foot it walks with a third of that error (measured 1.8 mm).
  const sim::RolloutResult anchored = sim::rollout(testing::defaultRobot(), g, {});
  RecordProperty("anchored_contact", describe(anchored));
  EXPECT_TRUE(anchored.walked) << describe(anchored);
  EXPECT_LT(anchored.metrics.max_touchdown_error, 0.5 * at_foot.metrics.max_touchdown_error) << describe(anchored);
}

TEST(Rollout, TheAnchoredContactConvergesAsTheIntegratorTightens) {
  // The anchors move only at their 1 ms updates, never at the integrator's steps, so the
  // physics does not depend on the steps taken: 10x tighter accuracy changes every metric by
  // less than 5 % (or 0.2 mm). (Anchors moved after every integrator step instead: the CoP
  // peak moved by 14 %.)
  const sim::PlannedGait g = plan(0.4, 0.8, gait::Cost::kVelocity);
  sim::RolloutOptions tight;
  tight.accuracy = 1e-4;
  const sim::RolloutResult a = sim::rollout(testing::defaultRobot(), g, {});
  const sim::RolloutResult b = sim::rollout(testing::defaultRobot(), g, tight);
  RecordProperty("default", describe(a));
  RecordProperty("accuracy_1e-4", describe(b));
  ASSERT_TRUE(a.walked) << describe(a);
  ASSERT_TRUE(b.walked) << describe(b);
  const auto near = [](double x, double ref) { return std::abs(x - ref) <= std::max(0.05 * std::abs(ref), 2e-4); };
  EXPECT_TRUE(near(a.metrics.cop_rms, b.metrics.cop_rms)) << describe(a) << "\n" << describe(b);
  EXPECT_TRUE(near(a.metrics.cop_max, b.metrics.cop_max)) << describe(a) << "\n" << describe(b);
  EXPECT_TRUE(near(a.metrics.max_slip, b.metrics.max_slip)) << describe(a) << "\n" << describe(b);
  EXPECT_TRUE(near(a.metrics.max_touchdown_error, b.metrics.max_touchdown_error)) << describe(a) << "\n" << describe(b);
  EXPECT_TRUE(near(a.metrics.max_pitch_error, b.metrics.max_pitch_error)) << describe(a) << "\n" << describe(b);
}

TEST(Rollout, WithoutSoleDampingTheStanceAnkleChattersAtTheControlRate) {
  // Stepping in place on the torque cost: the foot rocks on its stiff soles at a few hundred
  // hertz, and the ankle's rate term, sampled at 1 kHz, drives that rocking instead of damping
  // it. With less damping (c = 1, 300 N s/m per corner: the first anchored soles), torques flip
  // sign every tick at the effort limit and the stance foot shuffles; the default damping
  // (c = 2, 500 N s/m per corner) keeps the loop stable. (An ablation, as τ* removed is: it
  // shows why the default is what it is.)
  const sim::PlannedGait g = plan(0.0, 0.79, gait::Cost::kTorque);
  sim::RolloutOptions soft;
  soft.contact.dissipation = 1.0;
  soft.contact.friction_damping = 300.0;
  const sim::RolloutResult chatter = sim::rollout(testing::defaultRobot(), g, soft);
  const sim::RolloutResult calm = sim::rollout(testing::defaultRobot(), g, {});
  RecordProperty("undamped", describe(chatter));
  RecordProperty("default", describe(calm));
  std::printf("undamped: %s\ndefault:  %s\n", describe(chatter).c_str(), describe(calm).c_str());
  EXPECT_GT(chatter.metrics.saturated_fraction, 0.02) << describe(chatter);
  EXPECT_LT(calm.metrics.saturated_fraction, 0.002) << describe(calm);
  EXPECT_TRUE(calm.walked) << describe(calm);
  EXPECT_LT(calm.metrics.cop_rms, 0.25 * chatter.metrics.cop_rms);
  EXPECT_LT(calm.metrics.max_slip, 0.002);
}

TEST(Rollout, WithoutTheFeedForwardTorqueAFastGaitFalls) {
  // The longest, quickest step of the task space walks under the full controller and falls
  // without τ*. (A slow step, 0.4 m in 0.8 s, still walks on PD and balance alone, but about 16×
  // further from the plan in pitch: the feed-forward term is what makes it track.)
  const sim::PlannedGait fast = plan(1.2, 0.5, gait::Cost::kVelocity);
  sim::RolloutOptions o;
  o.controller.feedforward_scale = 0.0;
  const sim::RolloutResult with = sim::rollout(testing::defaultRobot(), fast, {});
  const sim::RolloutResult without = sim::rollout(testing::defaultRobot(), fast, o);
  RecordProperty("with", describe(with));
  RecordProperty("without", describe(without));
  EXPECT_TRUE(with.walked) << describe(with);
  EXPECT_FALSE(without.walked) << describe(without);
  EXPECT_TRUE(without.fell) << describe(without);

  const sim::PlannedGait slow = plan(0.4, 0.8, gait::Cost::kVelocity);
  const sim::RolloutResult slow_with = sim::rollout(testing::defaultRobot(), slow, {});
  const sim::RolloutResult slow_without = sim::rollout(testing::defaultRobot(), slow, o);
  RecordProperty("slow_with", describe(slow_with));
  RecordProperty("slow_without", describe(slow_without));
  EXPECT_GT(slow_without.metrics.max_pitch_error, 5.0 * slow_with.metrics.max_pitch_error)
      << describe(slow_with) << "\n" << describe(slow_without);
}

TEST(Rollout, TheCentreOfPressureIsComparedWithAPlannedZmpThatCouldBeReal) {
  // A plan whose feet carry (almost) nothing for a few ticks, as a blended transition can plan
  // a near-flight, has a planned ZMP that is a ratio of small numbers: here 1 N at 100 m. Those
  // ticks are left out of the CoP metrics; a loaded plan's ZMP off the soles (here 100 m for
  // 10 ticks) is held to the planned support, where the real CoP could at best be. (Before,
  // walks reported CoP errors of tens of metres.)
  sim::PlannedGait g = plan(0.4, 0.8, gait::Cost::kVelocity);
  const sim::RolloutResult before = sim::rollout(testing::defaultRobot(), g, {});
  for (std::size_t i = 300; i < 310; ++i) {
    g.samples[i].wrench_stance.force.y() = 1.0;
    g.samples[i].zmp_stance = 100.0;
  }
  for (std::size_t i = 400; i < 410; ++i) g.samples[i].zmp_stance = 100.0;
  const sim::RolloutResult r = sim::rollout(testing::defaultRobot(), g, {});
  RecordProperty("metrics", describe(r));
  EXPECT_TRUE(r.walked) << describe(r);
  EXPECT_LT(r.metrics.cop_max, 0.3) << describe(r);  // at most the sole's length from its toe
  EXPECT_LT(r.metrics.cop_rms, 2.0 * before.metrics.cop_rms) << describe(r);
}

TEST(Rollout, AFiveMillisecondHoldFalls) {
  sim::RolloutOptions o;
  o.controller.control_rate_hz = 200.0;
  const sim::RolloutResult r = sim::rollout(testing::defaultRobot(), plan(0.4, 0.8, gait::Cost::kVelocity), o);
  RecordProperty("metrics", describe(r));
  EXPECT_FALSE(r.walked) << describe(r);
  EXPECT_TRUE(r.fell) << describe(r);
  EXPECT_GT(r.fell_at_s, 0.0);
  EXPECT_LT(r.fell_at_s, 8.0);
}

TEST(Rollout, BadPlansAreRefused) {
  sim::PlannedGait empty;
  EXPECT_THROW(sim::rollout(testing::defaultRobot(), empty, {}), std::invalid_argument);
  sim::RolloutOptions o;
  o.steps = 0;
  EXPECT_THROW(sim::rollout(testing::defaultRobot(), plan(0.4, 0.8, gait::Cost::kVelocity), o), std::invalid_argument);
}

}  // namespace
}  // namespace gaitsweep
