// Solving the gait NLP: convergence from seeded starts, the solution checked on its dumped
// trajectory (not only on Ipopt's word), the torque cost, the corners of the task range,
// refinement and bit-for-bit reproducibility.

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>

#include <gtest/gtest.h>

#include "gaitsweep/gait/solver.hpp"
#include "gaitsweep/gait/trajectory.hpp"
#include "test_helpers.hpp"

namespace gaitsweep::gait {
namespace {

using Fixture = testing::GaitFixture;

/// The trajectory CSV as written by writeTrajectoryCsv, read back by column name.
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  double get(std::size_t row, const std::string& column) const {
    for (std::size_t c = 0; c < header.size(); ++c)
      if (header[c] == column) return std::stod(rows[row][c]);
    throw std::invalid_argument("no column " + column);
  }
};

Csv dumpAndRead(const GaitProblem& p, const SolveResult& r, double dt) {
  std::stringstream out;
  writeTrajectoryCsv(out, p.model(),
                     sampleTrajectory(p.model(), p.trajectory(), r.p, p.task(),
                                      p.options().single_support_ratio, dt,
                                      [&](double s) { return p.contactAt(r.x, s); }));
  Csv csv;
  std::string line;
  const auto split = [](const std::string& l) {
    std::vector<std::string> cells;
    std::stringstream ss(l);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    return cells;
  };
  std::getline(out, line);
  csv.header = split(line);
  while (std::getline(out, line)) csv.rows.push_back(split(line));
  return csv;
}

/// Checks at every collocation time that the trajectory meets the constraints, reading two
/// dumps: one sampled at the single-support knot spacing (its rows up to touchdown are the
/// single-support knots) and one at the double-support spacing (its rows from touchdown on
/// are the double-support knots, since r_p k_t is a whole number of those steps).
void checkDumpedTrajectory(const GaitProblem& p, const SolveResult& r) {
  const ProblemOptions& o = p.options();
  const double kt = p.task().kt_s, ks = p.task().ks_m, rp = o.single_support_ratio;
  const double h_ss = rp * kt / o.collocation_single;
  const double h_ds = (1.0 - rp) * kt / o.collocation_double;
  const double steps = rp * kt / h_ds;
  ASSERT_NEAR(steps, std::round(steps), 1e-9) << "touchdown must fall on the double-support grid";
  const model::Model& m = p.model();
  const double tol = 1e-6;
  const double weight = m.total_mass * m.gravity;
  const double sole = m.sole.toe_x - m.sole.heel_x;
  for (const bool ds_pass : {false, true}) {
    const Csv csv = dumpAndRead(p, r, ds_pass ? h_ds : h_ss);
    const std::size_t last = csv.rows.size() - 1;
    ASSERT_NEAR(csv.get(last, "t_s"), kt, 1e-9);
    if (!ds_pass) {
      // Cyclicity on the dump: q, q̇, q̈ at k_t are the leg-swapped values at 0.
      for (const char* prefix : {"q_", "qd_", "qdd_"})
        for (int j = 0; j < 6; ++j) {
          const double end = csv.get(last, prefix + m.joint_names[j]);
          const double start = csv.get(0, prefix + m.joint_names[m.leg_swap[j]]);
          EXPECT_NEAR(end, start, 1e-7 * std::max(1.0, std::abs(start))) << prefix << j;
        }
      // Lift-off at −k_s/2.
      EXPECT_NEAR(csv.get(0, "swing_x_m"), -0.5 * ks, tol);
      EXPECT_NEAR(csv.get(0, "swing_z_m"), 0.0, tol);
    }
    for (std::size_t i = 0; i < last; ++i) {
      const double t = csv.get(i, "t_s");
      const bool ds = t > rp * kt + 1e-9;
      if (ds != ds_pass) continue;
      // Rows are scaled by the weight and by the effort limits for Ipopt, whose tolerance
      // applies to the scaled rows.
      const double fz = csv.get(i, "stance_fz_N") + csv.get(i, "swing_fz_N");
      const double fx = csv.get(i, "stance_fx_N") + csv.get(i, "swing_fx_N");
      EXPECT_GE(fz, o.min_normal_force - tol * weight) << "t " << t;
      EXPECT_LE(std::abs(fx), o.friction * fz + tol * weight) << "t " << t;
      for (int j = 0; j < 6; ++j)
        EXPECT_LE(std::abs(csv.get(i, "tau_" + m.joint_names[j])), m.limits[j].effort * (1 + tol));
      // Centre of pressure of each loaded foot inside its sole with the margin.
      const auto cop = [&](const char* foot) {
        const double f = csv.get(i, std::string(foot) + "_fz_N");
        if (f < 1e-3 * fz) return;
        const double offset = -csv.get(i, std::string(foot) + "_my_Nm") / f;
        const double slack = tol * weight * sole / f;
        EXPECT_GE(offset, m.sole.heel_x + o.zmp_margin - slack) << foot << " t " << t;
        EXPECT_LE(offset, m.sole.toe_x - o.zmp_margin + slack) << foot << " t " << t;
      };
      cop("stance");
      if (!ds) continue;
      cop("swing");
      const int k = static_cast<int>(std::lround((t - rp * kt) / h_ds));
      if (k % o.planted_every == 0) {  // a planted knot
        EXPECT_NEAR(csv.get(i, "swing_x_m"), 0.5 * ks, tol) << "t " << t;
        EXPECT_NEAR(csv.get(i, "swing_z_m"), 0.0, tol) << "t " << t;
        EXPECT_NEAR(csv.get(i, "swing_pitch_rad"), 0.0, tol) << "t " << t;
      }
    }
  }
}

TEST(Solve, ConvergesFromMostSeedsAndTheDumpedTrajectoryHolds) {
  Fixture s;
  const GaitProblem p(s.m, s.traj, s.cyclic, s.options, {0.6, 0.8}, Cost::kVelocity);
  int converged = 0;
  double best = std::numeric_limits<double>::infinity();
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const SolveResult r = solve(p, s.start, seed);
    if (!r.converged()) continue;
    ++converged;
    best = std::min(best, r.score.cost);
    EXPECT_LT(r.score.max_violation, 1e-6) << "seed " << seed;
    EXPECT_LT(r.score.max_violation_dense, 0.1) << "seed " << seed;
    if (seed <= 2) checkDumpedTrajectory(p, r);
  }
  EXPECT_GE(converged, 4);
  EXPECT_GT(best, 0.0);
}

TEST(Solve, TorqueCostConverges) {
  Fixture s;
  const GaitProblem p(s.m, s.traj, s.cyclic, s.options, {0.6, 0.8}, Cost::kTorque);
  int converged = 0;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const SolveResult r = solve(p, s.start, seed);
    if (r.status == SolveStatus::kSuccess || r.status == SolveStatus::kAcceptable) {
      ++converged;
      EXPECT_LT(r.score.max_violation, 1e-5);
      // The torque cost is ∫|τ|² dt: at least standing still's ∫ τ_gravity².
      EXPECT_GT(r.score.cost, 100.0);
    }
  }
  EXPECT_GE(converged, 2);
}

struct Corner {
  double ks, kt;
};

class TaskRangeCorners : public ::testing::TestWithParam<Corner> {};

TEST_P(TaskRangeCorners, VelocityCostConverges) {
  Fixture s;
  const GaitProblem p(s.m, s.traj, s.cyclic, s.options, {GetParam().ks, GetParam().kt},
                      Cost::kVelocity);
  bool any = false;
  for (std::uint64_t seed = 1; seed <= 3 && !any; ++seed) {
    const SolveResult r = solve(p, s.start, seed);
    any = r.converged() && r.score.max_violation < 1e-5;
  }
  EXPECT_TRUE(any) << "ks " << GetParam().ks << " kt " << GetParam().kt;
}

INSTANTIATE_TEST_SUITE_P(Paper, TaskRangeCorners,
                         ::testing::Values(Corner{0.0, 0.5}, Corner{0.0, 1.08}, Corner{1.2, 0.5},
                                           Corner{1.2, 1.08}));

TEST(Solve, SameSeedReproducesBitForBit) {
  Fixture s;
  const GaitProblem p(s.m, s.traj, s.cyclic, s.options, {0.4, 0.9}, Cost::kVelocity);
  const SolveResult a = solve(p, s.start, 11), b = solve(p, s.start, 11);
  ASSERT_EQ(a.x.size(), b.x.size());
  EXPECT_EQ(std::memcmp(a.x.data(), b.x.data(), sizeof(double) * a.x.size()), 0);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_EQ(a.score.cost, b.score.cost);
  const Eigen::VectorXd s11 = drawStart(p, s.start, 11), s12 = drawStart(p, s.start, 12);
  EXPECT_GT((s11 - s12).norm(), 1e-3);  // different seeds, different starts
}

TEST(Solve, ReusedHessianDifferencesReachTheSameOptimum) {
  // hessian_reuse weights the last differences with new multipliers while x stays near
  // where they were taken; 0 takes them at every iterate. Same optimum either way, both
  // costs, and the reuse happens (the refinement rounds start next to the last solution).
  Fixture s;
  for (const Cost cost : {Cost::kVelocity, Cost::kTorque}) {
    ProblemOptions fresh = s.options, reuse = s.options;
    fresh.hessian_reuse = 0.0;
    reuse.hessian_reuse = 1e-2;
    const GaitProblem pf(s.m, s.traj, s.cyclic, fresh, {0.3, 0.7}, cost), pr(s.m, s.traj, s.cyclic, reuse, {0.3, 0.7}, cost);
    const SolveResult a = solve(pf, s.start, 3), b = solve(pr, s.start, 3);
    ASSERT_TRUE(a.converged()) << costName(cost) << " " << statusName(a.status);
    ASSERT_TRUE(b.converged()) << costName(cost) << " " << statusName(b.status);
    EXPECT_EQ(a.hessian_differences, a.hessians) << costName(cost);
    EXPECT_GT(a.hessians, 0);
    EXPECT_LT(b.hessian_differences, b.hessians) << costName(cost);
    EXPECT_NEAR(b.score.cost, a.score.cost, 1e-5 * a.score.cost) << costName(cost);
    EXPECT_LE(b.score.max_violation_dense, s.options.dense_tol) << costName(cost);
    EXPECT_LT(b.score.max_violation, 1e-5) << costName(cost);
    std::printf("%s: fresh %d iterations, %d Hessians; reuse %d iterations, %d of %d Hessians differenced\n",
                costName(cost), a.iterations, a.hessians, b.iterations, b.hessian_differences, b.hessians);
  }
}

TEST(Solve, RefineKeepsTheSolutionAndTightensIt) {
  Fixture s;
  const GaitProblem p(s.m, s.traj, s.cyclic, s.options, {0.6, 0.8}, Cost::kVelocity);
  const SolveResult r = solve(p, s.start, 1);
  ASSERT_TRUE(r.converged());
  const SolveResult f = refine(p, r.x);
  EXPECT_TRUE(f.status == SolveStatus::kSuccess || f.status == SolveStatus::kAcceptable)
      << statusName(f.status);
  EXPECT_NEAR(f.score.cost, r.score.cost, 1e-3 * r.score.cost);
  EXPECT_LT(f.score.max_violation, 1e-7);
}

TEST(Solve, LeastSquaresSplitIsSelectable) {
  Fixture s;
  s.options.split = Split::kLeastSquares;
  const GaitProblem p(s.m, s.traj, s.cyclic, s.options, {0.4, 0.8}, Cost::kVelocity);
  EXPECT_EQ(p.numW(), 0);
  const SolveResult r = solve(p, s.start, 1);
  EXPECT_EQ(r.w.size(), 0);
  EXPECT_TRUE(r.converged() || r.status == SolveStatus::kAcceptable) << statusName(r.status);
}

// Adaptive collocation (dense_tol, max_refinements): on by default, and its result reproducible.

/// One solve with adaptive collocation to dense_tol = 1e-3 in at most `rounds` rounds.
struct AdaptiveSolve {
  Fixture s;
  std::unique_ptr<GaitProblem> p;
  SolveResult r;
  AdaptiveSolve(Task task, Cost cost, int rounds, std::uint64_t seed = 1) {
    s.options.dense_tol = 1e-3;
    s.options.max_refinements = rounds;
    p = std::make_unique<GaitProblem>(s.m, s.traj, s.cyclic, s.options, task, cost);
    r = solve(*p, s.start, seed);
  }
};

TEST(AdaptiveCollocation, IsOnByDefaultAndOffWithAnInfiniteDenseTol) {
  Fixture s;
  EXPECT_EQ(ProblemOptions{}.dense_tol, 1e-3);
  EXPECT_EQ(ProblemOptions{}.max_refinements, 3);
  s.options.dense_tol = std::numeric_limits<double>::infinity();
  const GaitProblem p(s.m, s.traj, s.cyclic, s.options, {0.4, 0.5}, Cost::kVelocity);
  const SolveResult r = solve(p, s.start, 1);
  EXPECT_TRUE(r.converged());
  EXPECT_GT(r.score.max_violation_dense, 1e-3);  // today's optimum violates between the knots
  EXPECT_EQ(r.refinements, 0);
  EXPECT_TRUE(r.collocation.empty());
}

TEST(AdaptiveCollocation, WithoutRoundsADenseViolationEndsDenseInfeasible) {
  const AdaptiveSolve a({0.0, 0.5}, Cost::kVelocity, 0);
  const SolveResult& r = a.r;
  EXPECT_EQ(std::string(statusName(r.status)), "dense_infeasible");
  EXPECT_FALSE(r.converged());
  EXPECT_GT(r.score.max_violation_dense, 1e-3);
  EXPECT_EQ(r.refinements, 0);
}

TEST(AdaptiveCollocation, RoundsAddKnotsAtThePeaksAndTheRecordedCollocationRebuildsTheScore) {
  Fixture s;
  s.options.dense_tol = std::numeric_limits<double>::infinity();
  const GaitProblem plain(s.m, s.traj, s.cyclic, s.options, {0.4, 0.5}, Cost::kVelocity);
  const SolveResult before = solve(plain, s.start, 1);
  ASSERT_TRUE(before.converged());
  s.options.dense_tol = 1e-3;
  s.options.max_refinements = 3;
  const GaitProblem p(s.m, s.traj, s.cyclic, s.options, {0.4, 0.5}, Cost::kVelocity);
  const GaitProblem dense(s.m, s.traj, s.cyclic, s.options, {0.4, 0.5}, Cost::kVelocity, s.options.dense_dt);
  // The peaks of the unrefined optimum: inside (0, 1), above the bound, not at its knots.
  const std::vector<double> peaks = violationPeaks(p, dense, before.x, 1e-3);
  ASSERT_FALSE(peaks.empty());
  for (const double t : peaks) {
    EXPECT_GT(t, 0.0);
    EXPECT_LT(t, 1.0);
  }
  EXPECT_TRUE(violationPeaks(p, dense, before.x, 1e9).empty());
  // The score's pass over the dense grid gives the same knot violations, and so the same
  // peaks and the same next round, as a pass of their own.
  std::vector<double> dense_knots;
  const Score scored = scoreWith(p, dense, before.x, &dense_knots);
  EXPECT_EQ(dense_knots, dense.knotViolations(before.x));
  EXPECT_EQ(scored.max_violation_dense, *std::max_element(dense_knots.begin(), dense_knots.end()));
  EXPECT_EQ(violationPeaks(p, dense, dense_knots, 1e-3), peaks);
  const std::unique_ptr<GaitProblem> next = refinedProblem(p, dense, dense_knots, 1e-3);
  ASSERT_NE(next, nullptr);
  EXPECT_EQ(next->extraTimes(), refinedProblem(p, dense, before.x, 1e-3)->extraTimes());
  EXPECT_THROW(violationPeaks(p, dense, std::vector<double>(3, 1.0), 1e-3), std::invalid_argument);

  const SolveResult r = solve(p, s.start, 1);
  EXPECT_GE(r.refinements, 1);
  EXPECT_LE(r.refinements, 3);
  ASSERT_FALSE(r.collocation.empty());
  EXPECT_TRUE(std::is_sorted(r.collocation.begin(), r.collocation.end()));
  EXPECT_LT(r.score.max_violation_dense, 0.1 * before.score.max_violation_dense);
  EXPECT_TRUE(r.status == SolveStatus::kSuccess || r.status == SolveStatus::kDenseInfeasible) << statusName(r.status);
  EXPECT_EQ(r.converged(), r.score.max_violation_dense <= 1e-3);
  // The problem rebuilt from the recorded collocation scores the solution bit for bit.
  const GaitProblem again(s.m, s.traj, s.cyclic, s.options, {0.4, 0.5}, Cost::kVelocity, r.collocation);
  const Score sc = score(again, r.x);
  EXPECT_EQ(sc.cost, r.score.cost);
  EXPECT_EQ(sc.max_violation, r.score.max_violation);
  EXPECT_EQ(sc.max_violation_dense, r.score.max_violation_dense);
}

TEST(AdaptiveCollocation, TheStepThatRanOffItsHeelTodayHoldsEveryMillisecond) {
  // (0 m, 0.5 s), velocity: today's optimum puts the stance centre of pressure 5 cm behind
  // the heel between two collocation times and its hip torque 25 % over the limit.
  const AdaptiveSolve a({0.0, 0.5}, Cost::kVelocity, 6);
  const GaitProblem& p = *a.p;
  const SolveResult& r = a.r;
  ASSERT_EQ(std::string(statusName(r.status)), "success");
  EXPECT_LE(r.score.max_violation_dense, 1e-3);
  EXPECT_GE(r.refinements, 1);
  // Checked on its dumped trajectory, every 1 ms, in physical units.
  const model::Model& m = p.model();
  const Csv csv = dumpAndRead(p, r, 0.001);
  const double weight = m.total_mass * m.gravity;
  double worst_torque = 0.0, heel = 1.0, toe = -1.0;
  for (std::size_t i = 0; i + 1 < csv.rows.size(); ++i) {
    for (int j = 0; j < 6; ++j)
      worst_torque = std::max(worst_torque, std::abs(csv.get(i, "tau_" + m.joint_names[j])) / m.limits[j].effort);
    const double fz = csv.get(i, "stance_fz_N") + csv.get(i, "swing_fz_N");
    EXPECT_LE(std::abs(csv.get(i, "stance_fx_N") + csv.get(i, "swing_fx_N")), p.options().friction * fz + 1e-3 * weight);
    const double f = csv.get(i, "stance_fz_N");
    if (f < 1e-3 * fz) continue;
    const double offset = -csv.get(i, "stance_my_Nm") / f;
    heel = std::min(heel, offset);
    toe = std::max(toe, offset);
  }
  EXPECT_LE(worst_torque, 1.002);
  EXPECT_GE(heel, m.sole.heel_x);
  EXPECT_LE(toe, m.sole.toe_x);
}

}  // namespace
}  // namespace gaitsweep::gait
