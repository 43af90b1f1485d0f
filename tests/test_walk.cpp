// Walking anywhere: the blend of consecutive gaits (eq. 10) is C² at every switch, its inverse
// dynamics satisfy Simbody's equations of motion, a constant sequence is the single gait, and
// Simbody walks the planned walk, reporting a fall at the step where it happens.

#include <cmath>
#include <map>
#include <tuple>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "allocation_counter.hpp"
#include "gaitsweep/gait/problem.hpp"
#include "gaitsweep/gait/solver.hpp"
#include "gaitsweep/gait/transition.hpp"
#include "gaitsweep/plan/walk.hpp"
#include "gaitsweep/sim/rollout.hpp"
#include "simbody_residual.hpp"
#include "test_helpers.hpp"

namespace gaitsweep {
namespace {

using gait::Vec6;
using testing::g_allocations;

const testing::GaitFixture& fixture() {
  static const testing::GaitFixture f;
  return f;
}

const gait::StepPhases& phases() {
  static const gait::StepPhases p(fixture().options.single_support_ratio,
                                  fixture().options.split == gait::Split::kLeastSquares,
                                  fixture().options.load_share_points);
  return p;
}

/// A cyclic gait for the task: the seeded start (a nominal step plus a perturbation).
plan::StepGait startGait(double ks, double kt, std::uint64_t seed) {
  const testing::GaitFixture& f = fixture();
  const gait::GaitProblem problem(f.m, f.traj, f.cyclic, f.options, gait::Task{ks, kt}, gait::Cost::kVelocity);
  const Eigen::VectorXd x = gait::drawStart(problem, f.start, seed);
  return {{ks, kt}, problem.splineParameters(x), x.tail(problem.numW())};
}

/// The optimal gait for the task, solved once per test program.
const plan::StepGait& optimalGait(double ks, double kt) {
  static std::map<std::pair<double, double>, plan::StepGait> cache;
  const auto it = cache.find({ks, kt});
  if (it != cache.end()) return it->second;
  const testing::GaitFixture& f = fixture();
  const gait::GaitProblem problem(f.m, f.traj, f.cyclic, f.options, gait::Task{ks, kt}, gait::Cost::kVelocity);
  const gait::SolveResult r = gait::solve(problem, f.start, 1);
  EXPECT_TRUE(r.converged()) << gait::statusName(r.status);
  return cache.emplace(std::make_pair(ks, kt), plan::StepGait{{ks, kt}, r.p, r.w}).first->second;
}

plan::WalkPlan planWalk(const std::vector<plan::StepGait>& gaits, bool blend = true) {
  plan::WalkPlanner planner(fixture().m, fixture().traj, phases(), {0.001, blend});
  plan::WalkPlan walk;
  planner.plan(gaits, walk);
  return walk;
}

/// Joint vector of step n's plan order in step n + 1's (the legs swap at every step).
Vec6 swapped(const Vec6& v) {
  Vec6 out;
  for (int j = 0; j < 6; ++j) out[j] = v[fixture().m.leg_swap[j]];
  return out;
}

double scale(const Vec6& v) { return std::max(1.0, v.cwiseAbs().maxCoeff()); }

TEST(Blend, WeightIsTheC2QuinticWithFlatEnds) {
  const plan::BlendWeight a = plan::blendBC(0.0), b = plan::blendBC(1.0);
  EXPECT_EQ(a.b, 0.0);
  EXPECT_EQ(b.b, 1.0);
  for (const plan::BlendWeight& e : {plan::blendBC(1e-12), plan::blendBC(1.0 - 1e-12)}) {
    EXPECT_NEAR(e.db, 0.0, 1e-9);
    EXPECT_NEAR(e.ddb, 0.0, 1e-9);
  }
  EXPECT_DOUBLE_EQ(plan::blendBC(0.5).b, 0.5);
  const double h = 1e-6;
  for (double u = 0.05; u < 1.0; u += 0.1) {
    const plan::BlendWeight e = plan::blendBC(u);
    EXPECT_NEAR(e.db, (plan::blendBC(u + h).b - plan::blendBC(u - h).b) / (2 * h), 1e-7) << u;
    EXPECT_NEAR(e.ddb, (plan::blendBC(u + h).db - plan::blendBC(u - h).db) / (2 * h), 1e-6) << u;
    EXPECT_GE(e.db, 0.0);  // monotone
  }
}

TEST(Blend, PhaseInvertsTheTransitionsTimeAndTheDurationIsItsIntegral) {
  const double rp = 0.8;
  for (const auto& [ka, kb] : {std::pair{0.8, 0.7}, std::pair{0.55, 0.9}, std::pair{0.6, 0.6}, std::pair{1.0, 0.5}}) {
    // D = ∫₀¹ T(α) dα, T = b kb + (1 − b) ka, by Simpson's rule.
    const int n = 2000;
    double integral = 0.0;
    for (int i = 0; i <= n; ++i) {
      const double alpha = static_cast<double>(i) / n;
      const double b = plan::blendBC(alpha / rp).b;
      const double w = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
      integral += w * (b * kb + (1 - b) * ka);
    }
    integral /= 3.0 * n;
    const double d = plan::transitionDuration(ka, kb, rp);
    EXPECT_NEAR(d, integral, 1e-12) << ka << " → " << kb;
    EXPECT_DOUBLE_EQ(plan::transitionPhase(0.0, ka, kb, rp), 0.0);
    EXPECT_NEAR(plan::transitionPhase(d, ka, kb, rp), 1.0, 1e-14);
    EXPECT_NEAR(plan::transitionPhase(0.5 * rp * (ka + kb), ka, kb, rp), rp, 1e-14);
    // dα/dt = 1/T(α): the phase's slope by central differences.
    for (double t = 0.01; t < d - 0.01; t += 0.037) {
      const double alpha = plan::transitionPhase(t, ka, kb, rp);
      const double b = plan::blendBC(alpha / rp).b;
      const double slope = (plan::transitionPhase(t + 1e-6, ka, kb, rp) - plan::transitionPhase(t - 1e-6, ka, kb, rp)) / 2e-6;
      EXPECT_NEAR(slope, 1.0 / (b * kb + (1 - b) * ka), 1e-6) << t;
    }
  }
}

/// The largest gap in q, q̇, q̈ (relative) between each step's end and the next step's start.
double worstSwitchGap(const plan::WalkPlan& walk) {
  double worst = 0.0;
  for (std::size_t n = 0; n + 1 < walk.steps.size(); ++n) {
    const gait::TrajectorySample& end = walk.samples[walk.steps[n].first + walk.steps[n].count - 1];
    const gait::TrajectorySample& start = walk.samples[walk.steps[n + 1].first];
    worst = std::max({worst, (swapped(end.q) - start.q).cwiseAbs().maxCoeff() / scale(start.q),
                      (swapped(end.qd) - start.qd).cwiseAbs().maxCoeff() / scale(start.qd),
                      (swapped(end.qdd) - start.qdd).cwiseAbs().maxCoeff() / scale(start.qdd)});
  }
  return worst;
}

/// Optimal gaits (smooth, and their front foot planted in double support), with two transitions
/// in step time and stride, a repeated gait, and a large transition.
const std::vector<plan::StepGait>& mixedGaits() {
  static const std::vector<plan::StepGait> g = {optimalGait(0.4, 0.8), optimalGait(0.6, 0.7), optimalGait(0.6, 0.7),
                                               optimalGait(0.0, 0.8), optimalGait(0.4, 0.8)};
  return g;
}

TEST(WalkPlan, EverySwitchIsC2) {
  const plan::WalkPlan walk = planWalk(mixedGaits());
  ASSERT_EQ(walk.steps.size(), 5u);
  EXPECT_FALSE(walk.steps[0].blended);
  EXPECT_TRUE(walk.steps[1].blended);
  EXPECT_FALSE(walk.steps[2].blended);  // the same gait again
  EXPECT_TRUE(walk.steps[3].blended);
  const double gap = worstSwitchGap(walk);
  RecordProperty("worst_switch_gap", std::to_string(gap));
  EXPECT_LT(gap, 1e-9);

  // Inside every step the derivatives are those of the motion: q̇ and q̈ against central
  // differences of q and q̇ (sampled every 0.1 ms), across the touchdown and the end of the blend.
  const plan::WalkPlan fine = [] {
    plan::WalkPlanner planner(fixture().m, fixture().traj, phases(), {1e-4, true});
    plan::WalkPlan w;
    planner.plan(mixedGaits(), w);
    return w;
  }();
  // The gaits' own jerk is large near the step ends (measured: ~1e4 rad/s³), so the
  // differences' truncation error is measured on the steps that are no transition, and the
  // transitions must do as well as the gaits they blend.
  double worst[2][2] = {{0.0, 0.0}, {0.0, 0.0}};  // [blended][velocity, acceleration]
  for (const plan::WalkStep& s : fine.steps)
    for (int i = 1; i + 2 < s.count; ++i) {  // the last interval may be shorter than dt
      const gait::TrajectorySample& a = fine.samples[s.first + i - 1];
      const gait::TrajectorySample& b = fine.samples[s.first + i];
      const gait::TrajectorySample& c = fine.samples[s.first + i + 1];
      const double h = c.t - b.t;
      ASSERT_NEAR(b.t - a.t, h, 1e-12);
      // The blend ends at the touchdown, where q is C² but not C³: a central difference of q̇
      // that straddles it carries the jump in the jerk (first order in h).
      if (s.blended && std::abs(b.t - s.touchdown_s) < 0.5 * h) continue;
      double* w = worst[s.blended ? 1 : 0];
      w[0] = std::max(w[0], ((c.q - a.q) / (2 * h) - b.qd).cwiseAbs().maxCoeff() / scale(b.qd));
      w[1] = std::max(w[1], ((c.qd - a.qd) / (2 * h) - b.qdd).cwiseAbs().maxCoeff() / scale(b.qdd));
    }
  std::printf("worst relative finite-difference error: q̇ %.3g (pure steps %.3g), q̈ %.3g (pure steps %.3g); "
              "switch gap %.3g\n", worst[1][0], worst[0][0], worst[1][1], worst[0][1], gap);
  RecordProperty("worst_velocity_fd", std::to_string(worst[1][0]));
  RecordProperty("worst_acceleration_fd", std::to_string(worst[1][1]));
  EXPECT_LT(worst[0][0], 1e-4);
  EXPECT_LT(worst[0][1], 1e-2);
  EXPECT_LT(worst[1][0], 2.0 * worst[0][0]);
  EXPECT_LT(worst[1][1], 2.0 * worst[0][1]);

  // The torques follow: continuous across each switch (q̈ is), in the next step's order.
  for (std::size_t n = 0; n + 1 < walk.steps.size(); ++n) {
    const gait::TrajectorySample& end = walk.samples[walk.steps[n].first + walk.steps[n].count - 1];
    const gait::TrajectorySample& start = walk.samples[walk.steps[n + 1].first];
    EXPECT_LT((swapped(end.tau) - start.tau).cwiseAbs().maxCoeff(), 1e-6 * scale(start.tau)) << "step " << n;
  }
}

TEST(WalkPlan, ThePlannedZmpIsMeasuredAgainstTheSupport) {
  const plan::WalkPlan walk = planWalk(mixedGaits());
  const model::Model& m = fixture().m;
  for (const plan::WalkStep& s : walk.steps) {
    double excess = 0.0;
    int outside = 0;
    for (int i = 0; i < s.count; ++i) {
      const gait::TrajectorySample& x = walk.samples[s.first + i];
      const bool ds = x.phase == model::Phase::kDoubleSupport;
      const double zmp = plan::plannedZmp(x);
      const double e = std::max({0.0, m.sole.heel_x - zmp, zmp - ((ds ? x.swing[0] : 0.0) + m.sole.toe_x)});
      excess = std::max(excess, e);
      outside += e > 0.0;
    }
    EXPECT_EQ(s.zmp_excess_m, excess);
    EXPECT_EQ(s.zmp_outside, static_cast<double>(outside) / s.count);
    // An optimum keeps its ZMP inside the sole (its constraint holds on the dense grid).
    if (!s.blended) {
      EXPECT_LT(s.zmp_excess_m, 1e-3) << "plain step at " << s.start_s << " s";
    }
  }
}

TEST(WalkPlan, WithoutTheBlendTheSwitchJumps) {
  const plan::WalkPlan walk = planWalk(mixedGaits(), false);
  for (const plan::WalkStep& s : walk.steps) EXPECT_FALSE(s.blended);
  EXPECT_GT(worstSwitchGap(walk), 1e-3);
}

TEST(WalkPlan, TransitionTimingAndPlacement) {
  const plan::WalkPlan walk = planWalk(mixedGaits());
  const double rp = phases().singleSupportRatio();
  const plan::WalkStep& s1 = walk.steps[1];
  EXPECT_DOUBLE_EQ(s1.start_s, 0.8);
  EXPECT_NEAR(s1.duration_s, 0.7 - 0.5 * rp * (0.7 - 0.8), 1e-15);
  EXPECT_DOUBLE_EQ(s1.touchdown_s, 0.5 * rp * (0.8 + 0.7));
  EXPECT_DOUBLE_EQ(s1.x0_m, 0.2);
  EXPECT_DOUBLE_EQ(walk.steps[2].x0_m, 0.5);
  EXPECT_EQ(s1.stance_leg, 1);
  // The last sample ends the step; after the touchdown the double support is the new gait's.
  EXPECT_DOUBLE_EQ(walk.samples[s1.first + s1.count - 1].t, s1.duration_s);
  for (int i = 0; i < s1.count; ++i) {
    const gait::TrajectorySample& x = walk.samples[s1.first + i];
    EXPECT_EQ(x.phase == model::Phase::kDoubleSupport, x.t > s1.touchdown_s + 1e-12) << x.t;
  }
}

TEST(WalkPlan, ConstantSequenceIsTheSingleGait) {
  const testing::GaitFixture& f = fixture();
  const plan::StepGait g = startGait(0.4, 0.8, 7);
  const plan::WalkPlan walk = planWalk({g, g, g, g});
  const gait::GaitProblem problem(f.m, f.traj, f.cyclic, f.options, g.task, gait::Cost::kVelocity);
  const sim::PlannedGait single = sim::planGait(problem, g.p, g.w);
  for (int n = 0; n < 4; ++n) {
    const plan::WalkStep& s = walk.steps[n];
    EXPECT_FALSE(s.blended);
    EXPECT_DOUBLE_EQ(s.x0_m, 0.2 * n);
    ASSERT_EQ(s.count, static_cast<int>(single.samples.size()));
    for (int i = 0; i < s.count; ++i) {
      const gait::TrajectorySample& a = walk.samples[s.first + i];
      const gait::TrajectorySample& b = single.samples[i];
      ASSERT_EQ(a.t, b.t);
      ASSERT_EQ(a.q, b.q);
      ASSERT_EQ(a.qdd, b.qdd);
      ASSERT_EQ(a.tau, b.tau) << "step " << n << " sample " << i;
      ASSERT_EQ(a.wrench_swing.force, b.wrench_swing.force);
      ASSERT_EQ(a.load_share, b.load_share);
    }
  }
}

TEST(WalkPlan, BlendedInverseDynamicsSatisfySimbodysEquationsOfMotion) {
  const model::Model& m = fixture().m;
  const sim::SimbodyBiped sim(m.urdf_text, m.gravity);
  const plan::WalkPlan walk = planWalk(mixedGaits());
  model::Data d(m);
  double worst = 0.0;
  int checked = 0;
  for (const plan::WalkStep& s : walk.steps) {
    if (!s.blended) continue;
    for (int i = 0; i < s.count; i += 7) {
      const gait::TrajectorySample& x = walk.samples[s.first + i];
      model::forwardKinematics<double>(m, d, x.q, x.qd, x.qdd);  // the base state of the motion
      d.tau = x.tau;                                             // the planner's torques and wrenches
      d.wrench_stance = x.wrench_stance;
      d.wrench_swing = x.wrench_swing;
      const testing::Residual r = testing::simbodyResidual(sim, m, d, x.q, x.qd, x.qdd);
      double sc = m.total_mass * m.gravity;
      for (int j = 0; j < 6; ++j) sc = std::max(sc, std::abs(x.tau[j]));
      worst = std::max(worst, SimTK::max(SimTK::abs(r.with_tau)) / sc);
      ++checked;
    }
  }
  RecordProperty("worst_relative_residual", std::to_string(worst));
  EXPECT_GT(checked, 100);
  EXPECT_LT(worst, 1e-8);
}

TEST(WalkPlan, RefusesStepsThatDoNotFitNamingTheStep) {
  std::vector<plan::StepGait> g = {startGait(0.4, 0.8, 1), startGait(0.6, 0.7, 2), startGait(0.5, 0.7, 3)};
  const auto refused = [&](const std::string& needle) {
    try {
      planWalk(g);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what()).find(needle) != std::string::npos ? std::string() : std::string(e.what());
    }
    return std::string("not refused");
  };
  g[2].p.conservativeResize(10);
  EXPECT_EQ(refused("step 2 (ks 0.5 m, kt 0.7 s): the gait has 10 spline"), "");
  g[2] = startGait(0.5, 0.7, 3);
  g[1].task.kt_s = 0.0;
  EXPECT_EQ(refused("step 1 (ks 0.6 m, kt 0 s): the step time must be positive"), "");
  g[1].task.kt_s = std::nan("");
  EXPECT_EQ(refused("step 1"), "");
  g[1].task.kt_s = 0.7;
  g[1].task.ks_m = -0.1;
  EXPECT_EQ(refused("stride non-negative"), "");
  EXPECT_THROW(planWalk({}), std::invalid_argument);
}

TEST(WalkPlan, PlanningAllocatesNothingOnceSized) {
  plan::WalkPlanner planner(fixture().m, fixture().traj, phases());
  plan::WalkPlan walk;
  planner.reserve(walk, 8, 0.9);
  std::vector<plan::StepGait> g = mixedGaits();
  planner.plan(g, walk);  // warm
  const long before = g_allocations.load();
  planner.plan(g, walk);
  g.resize(3);  // shorter walk: no allocation either
  const long mid = g_allocations.load();
  planner.plan(g, walk);
  EXPECT_EQ(mid - before, 0);
  EXPECT_EQ(g_allocations.load() - mid, 0);
}

// --- Simbody walks the walk ---

sim::RolloutOptions rolloutOptions() { return sim::RolloutOptions{}; }

TEST(WalkRollout, ConstantSequenceWalksAsTheSingleGaitRollout) {
  const testing::GaitFixture& f = fixture();
  const plan::StepGait& g = optimalGait(0.4, 0.8);
  sim::RolloutOptions o = rolloutOptions();
  o.steps = 4;
  const gait::GaitProblem problem(f.m, f.traj, f.cyclic, f.options, g.task, gait::Cost::kVelocity);
  const sim::RolloutResult single = sim::rollout(f.m, sim::planGait(problem, g.p, g.w), o);
  const sim::RolloutResult walked = sim::rollout(f.m, planWalk({g, g, g, g}), o);
  EXPECT_TRUE(single.walked);
  EXPECT_EQ(walked.walked, single.walked);
  EXPECT_EQ(walked.steps, 4);
  EXPECT_NEAR(walked.simulated_s, single.simulated_s, 1e-12);
  EXPECT_NEAR(walked.metrics.max_pitch_error, single.metrics.max_pitch_error, 1e-9);
  EXPECT_NEAR(walked.metrics.max_slip, single.metrics.max_slip, 1e-9);
  EXPECT_NEAR(walked.metrics.max_touchdown_error, single.metrics.max_touchdown_error, 1e-9);
  EXPECT_NEAR(walked.metrics.cop_rms, single.metrics.cop_rms, 1e-9);
  ASSERT_EQ(walked.step_reports.size(), 4u);
  for (const sim::StepReport& r : walked.step_reports) {
    EXPECT_TRUE(r.reached);
    EXPECT_TRUE(r.walked) << sim::causeName(r.cause);
    EXPECT_TRUE(r.touchdown_seen);
  }
}

TEST(WalkRollout, BlendedTransitionsBetweenOptimalGaitsWalk) {
  const std::vector<plan::StepGait> g = {optimalGait(0.4, 0.8), optimalGait(0.4, 0.8), optimalGait(0.6, 0.7),
                                         optimalGait(0.6, 0.7), optimalGait(0.4, 0.8), optimalGait(0.4, 0.8)};
  const sim::RolloutResult r = sim::rollout(fixture().m, planWalk(g), rolloutOptions());
  EXPECT_TRUE(r.walked) << sim::causeName(r.cause) << " at step " << r.fell_at_step;
  EXPECT_EQ(r.fell_at_step, -1);
  ASSERT_EQ(r.step_reports.size(), 6u);
  EXPECT_TRUE(r.step_reports[2].blended);
  EXPECT_TRUE(r.step_reports[4].blended);
  for (const sim::StepReport& s : r.step_reports) EXPECT_TRUE(s.walked) << sim::causeName(s.cause);
}

/// `to` with the optimized transition from `from` (solved from the blend on the control points).
plan::StepGait withTransition(const plan::StepGait& from, const plan::StepGait& to, gait::SolveResult* out = nullptr) {
  const testing::GaitFixture& f = fixture();
  const gait::TransitionProblem t(f.m, f.traj, f.options, gait::Cost::kVelocity, from.task, from.p, to.task, to.p);
  gait::SolveResult r = gait::solveFrom(t.problem(), t.blendStart(to.w), f.options.tol);
  plan::StepGait g = to;
  g.transition_p = r.p;
  g.transition_w = r.w;
  if (out) *out = std::move(r);
  return g;
}

TEST(WalkTransition, OptimizedBetweenOptimaIsFeasibleC2AndWalks) {
  const plan::StepGait &a = optimalGait(0.4, 0.8), &b = optimalGait(0.6, 0.7);
  gait::SolveResult ab, ba;
  const std::vector<plan::StepGait> g = {a, a, withTransition(a, b, &ab), b, withTransition(b, a, &ba), a};
  // Between optima (their ends at rest where the task says) the transition holds every
  // constraint on the dense grid, as an optimum does.
  EXPECT_EQ(ab.status, gait::SolveStatus::kSuccess) << gait::statusName(ab.status);
  EXPECT_EQ(ba.status, gait::SolveStatus::kSuccess) << gait::statusName(ba.status);
  EXPECT_LE(ab.score.max_violation_dense, fixture().options.dense_tol)
      << ab.score.worst.worst_block << " at " << ab.score.worst.worst_t << " s";
  const plan::WalkPlan walk = planWalk(g);
  ASSERT_EQ(walk.steps.size(), 6u);
  for (int n : {2, 4}) {
    EXPECT_TRUE(walk.steps[n].optimized) << n;
    EXPECT_FALSE(walk.steps[n].blended) << n;
    EXPECT_DOUBLE_EQ(walk.steps[n].duration_s, g[n].task.kt_s);  // the new gait's own time
    EXPECT_DOUBLE_EQ(walk.steps[n].touchdown_s, fixture().options.single_support_ratio * g[n].task.kt_s);
  }
  EXPECT_FALSE(walk.steps[3].optimized);  // the gait it switched to, continued
  EXPECT_LT(worstSwitchGap(walk), 1e-9);
  // The optimized steps keep the planned ZMP on the support; at least the blended ones do not
  // do better.
  const plan::WalkPlan blended = planWalk({a, a, b, b, a, a});
  EXPECT_LE(walk.steps[2].zmp_excess_m, 1e-3);
  EXPECT_LE(walk.steps[2].zmp_excess_m, blended.steps[2].zmp_excess_m + 1e-9);
  const sim::RolloutResult r = sim::rollout(fixture().m, walk, rolloutOptions());
  EXPECT_TRUE(r.walked) << sim::causeName(r.cause) << " at step " << r.fell_at_step;
  for (const sim::StepReport& s : r.step_reports) EXPECT_TRUE(s.walked) << sim::causeName(s.cause);
  // A transition that does not fit the walk is refused, naming the step.
  std::vector<plan::StepGait> bad = g;
  bad[2].transition_w.resize(0);
  try {
    planWalk(bad);
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("step 2"));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("optimized transition"));
  }
}

TEST(WalkRollout, AJumpTheControllerCannotFollowIsAFallAtThatStep) {
  // Three steps in place, then a 1.2 m stride in 0.5 s without a blend.
  const std::vector<plan::StepGait> g = {optimalGait(0.0, 0.8), optimalGait(0.0, 0.8), optimalGait(0.0, 0.8),
                                         optimalGait(1.2, 0.5), optimalGait(1.2, 0.5)};
  const sim::RolloutResult r = sim::rollout(fixture().m, planWalk(g, false), rolloutOptions());
  EXPECT_TRUE(r.fell);
  EXPECT_FALSE(r.walked);
  EXPECT_EQ(r.fell_at_step, 3) << "fell at " << r.fell_at_s << " s (" << sim::causeName(r.cause) << ")";
  ASSERT_EQ(r.step_reports.size(), 5u);
  for (int n = 0; n < 3; ++n) EXPECT_TRUE(r.step_reports[n].walked) << n;
  EXPECT_TRUE(r.step_reports[3].fell);
  EXPECT_FALSE(r.step_reports[4].reached);
}

}  // namespace
}  // namespace gaitsweep
