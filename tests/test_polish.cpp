// The polish's own solvers: the dual active-set QP against the KKT conditions of random
// convex QPs (equalities, two-sided and one-sided rows, bounds, dependent and contradictory
// rows, a hint right or wrong), and the SQP on the gait NLP against Ipopt's solution.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>
#include <gtest/gtest.h>

#include "dual_qp.hpp"
#include "gaitsweep/gait/solver.hpp"
#include "sqp.hpp"
#include "test_helpers.hpp"

namespace gaitsweep::polish {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// min ½ dᵀBd + gᵀd s.t. lower ≤ A d ≤ upper, xl ≤ d ≤ xu.
struct RandomQp {
  Eigen::MatrixXd B, L, A;
  Eigen::VectorXd g, lower, upper, xl, xu;
};

/// A random strictly convex QP that is feasible (every row holds at a random point d0): rows of
/// four kinds (equality, two-sided, only a lower bound, only an upper bound), most of them
/// active at the optimum because the unconstrained minimum lies far from d0.
RandomQp randomQp(std::mt19937_64& rng, int n, int m, bool equalities = true) {
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  RandomQp q;
  const Eigen::MatrixXd M = Eigen::MatrixXd::NullaryExpr(n, n, [&] { return gauss(rng); });
  q.B = M * M.transpose() + 0.1 * Eigen::MatrixXd::Identity(n, n);
  q.L = Eigen::LLT<Eigen::MatrixXd>(q.B).matrixL();
  q.g = 10.0 * Eigen::VectorXd::NullaryExpr(n, [&] { return gauss(rng); });
  q.A = Eigen::MatrixXd::NullaryExpr(m, n, [&] { return gauss(rng); });
  const Eigen::VectorXd d0 = Eigen::VectorXd::NullaryExpr(n, [&] { return 0.3 * gauss(rng); });
  const Eigen::VectorXd v0 = q.A * d0;
  q.lower.resize(m);
  q.upper.resize(m);
  for (int r = 0; r < m; ++r) {
    const double below = unit(rng), above = unit(rng);
    switch (r % 4 == 0 && (!equalities || r / 4 >= n / 2) ? 1 : r % 4) {  // at most n/2 equalities
      case 0: q.lower[r] = q.upper[r] = v0[r]; break;
      case 1: q.lower[r] = v0[r] - below, q.upper[r] = v0[r] + above; break;
      case 2: q.lower[r] = v0[r] - below, q.upper[r] = kInf; break;
      default: q.lower[r] = -kInf, q.upper[r] = v0[r] + above; break;
    }
  }
  q.xl = d0.array() - 1.0;
  q.xu = d0.array() + 1.0;
  q.xl[0] = -kInf;  // one free variable
  q.xu[0] = kInf;
  return q;
}

/// The KKT conditions of the QP at the result: stationarity, feasibility, multipliers only on
/// constraints at their bounds, with the sign of the bound (upper > 0, lower < 0).
void expectKkt(const RandomQp& q, const DualQpResult& r, double tol) {
  ASSERT_TRUE(r.solved);
  const Eigen::VectorXd residual = q.B * r.d + q.g + q.A.transpose() * r.lambda + r.nu;
  EXPECT_LT(residual.lpNorm<Eigen::Infinity>(), tol) << "stationarity";
  const Eigen::VectorXd v = q.A * r.d;
  for (int i = 0; i < q.A.rows(); ++i) {
    EXPECT_GE(v[i], q.lower[i] - tol) << "row " << i;
    EXPECT_LE(v[i], q.upper[i] + tol) << "row " << i;
    if (q.lower[i] == q.upper[i]) continue;
    if (r.lambda[i] > tol) {
      EXPECT_NEAR(v[i], q.upper[i], tol) << "row " << i << " pushes without being at its upper bound";
    }
    if (r.lambda[i] < -tol) {
      EXPECT_NEAR(v[i], q.lower[i], tol) << "row " << i << " pulls without being at its lower bound";
    }
  }
  for (int i = 0; i < r.d.size(); ++i) {
    EXPECT_GE(r.d[i], q.xl[i] - tol);
    EXPECT_LE(r.d[i], q.xu[i] + tol);
    if (r.nu[i] > tol) {
      EXPECT_NEAR(r.d[i], q.xu[i], tol);
    }
    if (r.nu[i] < -tol) {
      EXPECT_NEAR(r.d[i], q.xl[i], tol);
    }
  }
}

std::string historyOf(const SqpResult& r) {
  std::string out;
  char line[160];
  for (const SqpIterate& h : r.history) {
    std::snprintf(line, sizeof line, "cost %.9g violation %.3g stationarity %.3g qp steps %d alpha %.3g%s\n", h.cost,
                  h.violation, h.stationarity, h.qp_steps, h.alpha, h.kept_hessian ? " (kept Hessian)" : "");
    out += line;
  }
  return out + r.reason;
}

double objective(const RandomQp& q, const Eigen::VectorXd& d) { return 0.5 * d.dot(q.B * d) + q.g.dot(d); }

TEST(DualQp, SolvesRandomConvexQpsToTheirKktConditions) {
  std::mt19937_64 rng(5);
  int active_total = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 6 + trial % 10, m = 4 + (trial * 7) % 24;
    const RandomQp q = randomQp(rng, n, m);
    const DualQpResult r = solveDualQp(q.L, q.g, q.A, q.lower, q.upper, q.xl, q.xu, {}, 1e-10, 10000);
    SCOPED_TRACE("trial " + std::to_string(trial));
    expectKkt(q, r, 1e-7);
    active_total += static_cast<int>(r.active.size());
    // From its own working set as the hint: the same optimum in one working-set solve.
    const DualQpResult warm = solveDualQp(q.L, q.g, q.A, q.lower, q.upper, q.xl, q.xu, r.active, 1e-10, 10000);
    expectKkt(q, warm, 1e-7);
    EXPECT_NEAR(objective(q, warm.d), objective(q, r.d), 1e-8 * (1.0 + std::abs(objective(q, r.d))));
    EXPECT_EQ(warm.steps, 1);
    // From a wrong hint (every inequality row at its upper bound): still the optimum.
    std::vector<std::pair<int, int>> wrong;
    for (int i = 0; i < m; ++i)
      if (std::isfinite(q.upper[i]) && q.lower[i] != q.upper[i]) wrong.emplace_back(i, 1);
    const DualQpResult other = solveDualQp(q.L, q.g, q.A, q.lower, q.upper, q.xl, q.xu, wrong, 1e-10, 10000);
    expectKkt(q, other, 1e-7);
    EXPECT_NEAR(objective(q, other.d), objective(q, r.d), 1e-8 * (1.0 + std::abs(objective(q, r.d))));
  }
  EXPECT_GT(active_total, 100);  // the QPs were constrained, not solved by their free minimum
}

TEST(DualQp, HoldsADependentButConsistentEqualityAndRefusesContradictoryRows) {
  std::mt19937_64 rng(11);
  RandomQp q = randomQp(rng, 8, 8);
  // Row 8 = 2 × row 0 (an equality) with the matching bound: dependent, consistent.
  q.A.conservativeResize(9, Eigen::NoChange);
  q.lower.conservativeResize(9);
  q.upper.conservativeResize(9);
  q.A.row(8) = 2.0 * q.A.row(0);
  q.lower[8] = q.upper[8] = 2.0 * q.lower[0];
  const DualQpResult r = solveDualQp(q.L, q.g, q.A, q.lower, q.upper, q.xl, q.xu, {}, 1e-10, 10000);
  expectKkt(q, r, 1e-7);
  // The same row bounded away from it: no d meets both.
  q.lower[8] = q.upper[8] = 2.0 * q.lower[0] + 1.0;
  const DualQpResult bad = solveDualQp(q.L, q.g, q.A, q.lower, q.upper, q.xl, q.xu, {}, 1e-10, 10000);
  EXPECT_FALSE(bad.solved);
  EXPECT_TRUE(bad.infeasible);
  // Two inequality rows on one direction whose ranges do not meet.
  RandomQp p = randomQp(rng, 5, 2);
  p.A.row(1) = p.A.row(0);
  p.lower[1] = p.upper[0] + 1.0;
  p.upper[1] = kInf;
  p.lower[0] = -kInf;
  const DualQpResult none = solveDualQp(p.L, p.g, p.A, p.lower, p.upper, p.xl, p.xu, {}, 1e-10, 10000);
  EXPECT_FALSE(none.solved);
  EXPECT_TRUE(none.infeasible);
}

TEST(DualQp, SolvesWithoutEqualitiesOrHintAndWithDuplicatedRowsOfLargeNorm) {
  // The cold path (no equality, no hint: from the unconstrained minimum), and inequality
  // rows that appear twice at a norm of 1e5, where a row's value rounds differently in a
  // scan (one matrix-vector product) and in its own dot product: the solve must end.
  std::mt19937_64 rng(17);
  for (int trial = 0; trial < 20; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    RandomQp q = randomQp(rng, 10 + trial % 5, 16, false);
    const DualQpResult cold = solveDualQp(q.L, q.g, q.A, q.lower, q.upper, q.xl, q.xu, {}, 1e-10, 10000);
    expectKkt(q, cold, 1e-7);
    const int m = static_cast<int>(q.A.rows());
    q.A.conservativeResize(2 * m, Eigen::NoChange);
    q.lower.conservativeResize(2 * m);
    q.upper.conservativeResize(2 * m);
    q.A.topRows(m) *= 1e5;
    q.lower.head(m) *= 1e5;
    q.upper.head(m) *= 1e5;
    q.A.bottomRows(m) = q.A.topRows(m);
    q.lower.tail(m) = q.lower.head(m);
    q.upper.tail(m) = q.upper.head(m);
    const DualQpResult twice = solveDualQp(q.L, q.g, q.A, q.lower, q.upper, q.xl, q.xu, {}, 1e-10, 10000);
    ASSERT_TRUE(twice.solved);
    EXPECT_LT(twice.steps, 200);
    EXPECT_NEAR(objective(q, twice.d), objective(q, cold.d), 1e-6 * (1.0 + std::abs(objective(q, cold.d))));
  }
}

TEST(DualQp, StopsAtItsStepBudget) {
  std::mt19937_64 rng(3);
  const RandomQp q = randomQp(rng, 12, 24);
  const DualQpResult full = solveDualQp(q.L, q.g, q.A, q.lower, q.upper, q.xl, q.xu, {}, 1e-10, 10000);
  ASSERT_TRUE(full.solved);
  ASSERT_GT(full.steps, 3);
  const DualQpResult cut = solveDualQp(q.L, q.g, q.A, q.lower, q.upper, q.xl, q.xu, {}, 1e-10, 2);
  EXPECT_FALSE(cut.solved);
  EXPECT_FALSE(cut.infeasible);
  EXPECT_LE(cut.steps, 2 + 12);  // one add may drop what it must before it stops
}

using Fixture = testing::GaitFixture;

/// Ipopt's solution at (0.6 m, 0.8 s) from seed 1, solved once for the tests below, and the
/// problem with the collocation it ended with (its refinement rounds added knots).
struct IpoptSolution {
  Fixture s;
  gait::SolveResult ipopt;
  std::unique_ptr<gait::GaitProblem> problem;
  IpoptSolution() {
    const gait::GaitProblem uniform(s.m, s.traj, s.cyclic, s.options, {0.6, 0.8}, gait::Cost::kVelocity);
    ipopt = gait::solve(uniform, s.start, 1);
    problem = std::make_unique<gait::GaitProblem>(s.m, s.traj, s.cyclic, s.options, gait::Task{0.6, 0.8},
                                                  gait::Cost::kVelocity, ipopt.collocation);
  }
};

const IpoptSolution& ipoptSolution() {
  static const IpoptSolution solved;
  return solved;
}

/// Ipopt's solution with each coordinate moved by up to 2 mrad: infeasible, at another cost.
Eigen::VectorXd perturbedSolution(const IpoptSolution& at) {
  Eigen::VectorXd x0 = at.ipopt.x;
  for (int i = 0; i < at.problem->numZ(); ++i) x0[i] += 2e-3 * std::sin(0.7 * i);
  return x0;
}
/// The SQP's feasibility test the problem's, the given stationarity test, no work budget (a
/// harsher start than a prediction).
SqpOptions unbudgeted(const Fixture& s, double stationarity) {
  SqpOptions options;
  options.feasibility_tol = s.options.constr_viol_tol;
  options.stationarity_tol = stationarity;
  options.max_total_qp_steps = 100000;
  return options;
}

TEST(Sqp, ConvergesFromAPerturbedSolutionToIpoptsOptimumInAFewIterations) {
  // Ipopt's solution at (0.6 m, 0.8 s), each coordinate moved by up to 2 mrad:
  // infeasible, at another cost; the SQP finds the same KKT point again.
  const IpoptSolution& at = ipoptSolution();
  const Fixture& s = at.s;
  const gait::SolveResult& ipopt = at.ipopt;
  ASSERT_TRUE(ipopt.converged()) << gait::statusName(ipopt.status);
  const gait::GaitProblem& problem = *at.problem;
  const Eigen::VectorXd x0 = perturbedSolution(at);
  ASSERT_GT(problem.violation(x0).max, 1e-2);
  SqpOptions options = unbudgeted(s, s.options.tol);
  const SqpResult r = sqp(problem, x0, options);
  ASSERT_TRUE(r.converged) << historyOf(r);
  EXPECT_LE(r.violation, 1e-6);
  EXPECT_LE(problem.violation(r.point.x).max, 1e-5);
  gait::Evaluation e;
  problem.evaluate(r.point.x, false, e);
  EXPECT_NEAR(e.cost, ipopt.score.cost, 1e-5 * ipopt.score.cost);
  EXPECT_EQ(static_cast<int>(r.history.size()), r.iterations + 1);
  EXPECT_GT(r.history.front().violation, 1e-2);
  EXPECT_LE(r.history.back().violation, 1e-6);
  // What the history records of each step (what bench/sqp_trace.cpp prints): near the
  // solution a full Newton step changes the cost by what the QP's model predicts.
  for (std::size_t i = 1; i + 1 < r.history.size(); ++i) {
    const SqpIterate& h = r.history[i];
    EXPECT_GT(h.step, 0.0) << i;
    EXPECT_FALSE(h.active.empty()) << i;
    if (h.alpha != 1.0) continue;
    const double actual = h.cost - r.history[i + 1].cost;
    EXPECT_NEAR(h.predicted, actual, 0.2 * std::abs(actual) + 1e-9 * std::abs(h.cost)) << i << historyOf(r);
  }
  // A refinement round from that point, its multipliers and Hessian differences: the same
  // point, at once (the added knots hold).
  std::vector<double> added = ipopt.collocation;
  added.insert(added.end(), {0.37, 0.93});
  std::sort(added.begin(), added.end());
  const gait::GaitProblem more(s.m, s.traj, s.cyclic, s.options, {0.6, 0.8}, gait::Cost::kVelocity, added);
  const SqpWarm warm{{r.point.x, gait::carryRows(problem, more, r.point.lambda), r.point.nu}, &problem, &r.parts};
  const SqpResult again = sqp(more, Eigen::VectorXd(), options, &warm);
  ASSERT_TRUE(again.converged) << historyOf(again);
  EXPECT_LE(again.iterations, 3);
  more.evaluate(again.point.x, false, e);
  EXPECT_NEAR(e.cost, ipopt.score.cost, 1e-4 * ipopt.score.cost);
  // Its work budget: the first QP alone takes more steps than 100.
  options.max_total_qp_steps = 100;
  const SqpResult cut = sqp(problem, x0, options);
  EXPECT_FALSE(cut.converged);
  EXPECT_EQ(cut.reason, "qp_budget");
  EXPECT_EQ(cut.iterations, 1);
}

/// Ipopt's solution with each coordinate moved by up to `amplitude` (as a prediction near it),
/// and the polish's SQP settings for its problem (without a work budget).
struct NearSolution {
  Eigen::VectorXd x0;
  SqpOptions options;
};
/// The problem's cost at x.
double costAt(const gait::GaitProblem& problem, const Eigen::VectorXd& x) {
  gait::Evaluation e;
  problem.evaluate(x, false, e);
  return e.cost;
}

NearSolution nearIpoptsSolution(const IpoptSolution& at, double amplitude) {
  NearSolution near{at.ipopt.x, polishSqpOptions(*at.problem, 0.0, 0.0, 12)};
  for (int i = 0; i < at.problem->numZ(); ++i) near.x0[i] += amplitude * std::sin(0.7 * i);
  near.options.max_total_qp_steps = 100000;
  return near;
}

TEST(Sqp, KeepsTheLastHessianWhereOnlyFeasibilityIsMissing) {
  // Near Ipopt's solution with the polish's settings: an iterate that is stationary and only
  // infeasible takes its step with the last Hessian, and a refinement round that starts at a
  // stationary point with the last round's; both end where weighting every Hessian anew ends.
  const IpoptSolution& at = ipoptSolution();
  ASSERT_TRUE(at.ipopt.converged()) << gait::statusName(at.ipopt.status);
  const gait::GaitProblem& problem = *at.problem;
  const auto [x0, options] = nearIpoptsSolution(at, 3e-4);
  SqpOptions anew = options;
  anew.reuse_stationary_hessian = false;
  const SqpResult kept = sqp(problem, x0, options), fresh = sqp(problem, x0, anew);
  ASSERT_TRUE(kept.converged) << historyOf(kept);
  ASSERT_TRUE(fresh.converged) << historyOf(fresh);
  EXPECT_EQ(fresh.hessians, fresh.iterations);
  EXPECT_LT(kept.hessians, kept.iterations) << historyOf(kept);
  int kept_steps = 0;
  for (std::size_t i = 0; i + 1 < kept.history.size(); ++i) {
    const SqpIterate& h = kept.history[i];
    if (!h.kept_hessian) continue;
    ++kept_steps;
    EXPECT_GT(i, 0u);  // a cold start has no Hessian to keep
    EXPECT_LE(h.stationarity, options.stationarity_tol) << i;
    EXPECT_GT(h.violation, options.feasibility_tol) << i;
  }
  EXPECT_EQ(kept_steps, kept.iterations - kept.hessians);
  const double fresh_cost = costAt(problem, fresh.point.x);
  EXPECT_NEAR(costAt(problem, kept.point.x), fresh_cost, 1e-6 * std::abs(fresh_cost));
  // A round with two more knots, from that point: its first step keeps the given Hessian.
  std::vector<double> added = at.ipopt.collocation;
  added.insert(added.end(), {0.37, 0.93});
  std::sort(added.begin(), added.end());
  const gait::GaitProblem more(at.s.m, at.s.traj, at.s.cyclic, at.s.options, {0.6, 0.8}, gait::Cost::kVelocity, added);
  ASSERT_EQ(kept.hessian.rows(), problem.numVariables());
  const SqpWarm warm{{kept.point.x, gait::carryRows(problem, more, kept.point.lambda), kept.point.nu},
                     &problem, &kept.parts, kept.augment, &kept.hessian};
  const SqpResult round = sqp(more, Eigen::VectorXd(), options, &warm);
  ASSERT_TRUE(round.converged) << historyOf(round);
  if (round.iterations > 0) {
    EXPECT_TRUE(round.history.front().kept_hessian) << historyOf(round);
  }
  EXPECT_NEAR(costAt(more, round.point.x), fresh_cost, 1e-4 * std::abs(fresh_cost));
}

TEST(Sqp, CorrectsTheCurvatureOfAFullStepFromAStationaryPoint) {
  // Near Ipopt's solution with the polish's settings: a full step from a stationary iterate
  // leaves the rows infeasible by their curvature; with its second-order correction the SQP
  // needs fewer iterations to the same point.
  const IpoptSolution& at = ipoptSolution();
  ASSERT_TRUE(at.ipopt.converged()) << gait::statusName(at.ipopt.status);
  const gait::GaitProblem& problem = *at.problem;
  const auto [x0, options] = nearIpoptsSolution(at, 1e-3);
  SqpOptions plain = options;
  plain.correct_feasibility = false;
  const SqpResult corrected = sqp(problem, x0, options), uncorrected = sqp(problem, x0, plain);
  ASSERT_TRUE(corrected.converged) << historyOf(corrected);
  ASSERT_TRUE(uncorrected.converged) << historyOf(uncorrected);
  EXPECT_GT(corrected.corrections, uncorrected.corrections) << historyOf(corrected);
  EXPECT_LT(corrected.iterations, uncorrected.iterations) << historyOf(corrected) << "\n" << historyOf(uncorrected);
  const double uncorrected_cost = costAt(problem, uncorrected.point.x);
  EXPECT_NEAR(costAt(problem, corrected.point.x), uncorrected_cost, 1e-5 * std::abs(uncorrected_cost));
  EXPECT_LE(problem.violation(corrected.point.x).max, 1e-5);
}

TEST(Sqp, ConvergesOnlyOnceItsLastStepChangedTheCostByLittle) {
  // The same perturbed solution at a loose stationarity: the SQP stops while its last step
  // still moved the cost; asked that the last step change it by a tenth of that at most, it
  // takes more iterations and ends where its last step barely moved it.
  const IpoptSolution& at = ipoptSolution();
  const Fixture& s = at.s;
  ASSERT_TRUE(at.ipopt.converged()) << gait::statusName(at.ipopt.status);
  const gait::GaitProblem& problem = *at.problem;
  const Eigen::VectorXd x0 = perturbedSolution(at);
  SqpOptions options = unbudgeted(s, 1e-1);
  const auto lastChange = [](const SqpResult& r) {
    const std::size_t n = r.history.size();
    return n < 2 ? 0.0 : std::abs(r.history[n - 1].cost - r.history[n - 2].cost) / std::abs(r.history[n - 1].cost);
  };
  const SqpResult loose = sqp(problem, x0, options);
  ASSERT_TRUE(loose.converged) << historyOf(loose);
  const double moved = lastChange(loose);
  ASSERT_GT(moved, 1e-12) << historyOf(loose);
  options.converged_change = 0.1 * moved;
  const SqpResult settled = sqp(problem, x0, options);
  ASSERT_TRUE(settled.converged) << historyOf(settled);
  EXPECT_GT(settled.iterations, loose.iterations);
  EXPECT_LE(lastChange(settled), options.converged_change) << historyOf(settled);
}

TEST(Sqp, EndsAtTheLastIterateThatMetItsLooserTestWhenItStopsShortOfTheTightOne) {
  // The perturbed solution with a test it cannot meet in 6 iterations (1e-14): it stops at its
  // iteration limit, unless it may accept a looser one (1e-1), which it then ends at: the last
  // iterate that met it, feasible, its record last in the history.
  const IpoptSolution& at = ipoptSolution();
  const Fixture& s = at.s;
  ASSERT_TRUE(at.ipopt.converged()) << gait::statusName(at.ipopt.status);
  const gait::GaitProblem& problem = *at.problem;
  const Eigen::VectorXd x0 = perturbedSolution(at);
  SqpOptions options = unbudgeted(s, 1e-14);
  options.max_iterations = 6;
  const SqpResult strict = sqp(problem, x0, options);
  ASSERT_FALSE(strict.converged) << historyOf(strict);
  EXPECT_EQ(strict.reason, "max_iterations");
  options.accept_stationarity = 1e-1;
  const SqpResult r = sqp(problem, x0, options);
  ASSERT_TRUE(r.converged) << historyOf(r);
  EXPECT_TRUE(r.loose);
  EXPECT_EQ(r.reason, "converged");
  EXPECT_EQ(r.iterations, options.max_iterations);
  EXPECT_LE(r.stationarity, options.accept_stationarity);
  EXPECT_LE(r.violation, options.feasibility_tol);
  EXPECT_LE(problem.violation(r.point.x).max, 1e-5);
  // Its iterates' records, then the one it ended at: the last iterate that met the looser test.
  ASSERT_EQ(static_cast<int>(r.history.size()), r.iterations + 2) << historyOf(r);
  std::size_t last = 0;
  for (std::size_t i = 1; i + 1 < r.history.size(); ++i)
    if (r.history[i].stationarity <= options.accept_stationarity && r.history[i].violation <= options.feasibility_tol)
      last = i;
  ASSERT_GT(last, 0u) << historyOf(r);
  EXPECT_EQ(r.history.back().cost, r.history[last].cost);
  EXPECT_NEAR(costAt(problem, r.point.x), r.history[last].cost / problem.objectiveScale(),
              1e-9 * std::abs(r.history[last].cost / problem.objectiveScale()));
  // A tight test the SQP meets: no looser ending.
  options.stationarity_tol = 1e-1;
  const SqpResult tight = sqp(problem, x0, options);
  ASSERT_TRUE(tight.converged);
  EXPECT_FALSE(tight.loose);
}

TEST(Sqp, ThePolishsSettingsAreEachCostsOwnUnlessGiven) {
  Fixture s;
  const gait::GaitProblem velocity(s.m, s.traj, s.cyclic, s.options, {0.6, 0.8}, gait::Cost::kVelocity);
  const gait::GaitProblem torque(s.m, s.traj, s.cyclic, s.options, {0.6, 0.8}, gait::Cost::kTorque);
  const SqpOptions v = polishSqpOptions(velocity, 0.0, 0.0, 60);
  EXPECT_EQ(v.stationarity_tol, 1e-2);
  EXPECT_EQ(v.accept_stationarity, 0.0);
  EXPECT_EQ(v.converged_change, std::numeric_limits<double>::infinity());
  EXPECT_EQ(v.feasibility_tol, s.options.constr_viol_tol);
  EXPECT_EQ(v.max_iterations, SqpOptions().max_iterations);  // its own cap, below 60
  EXPECT_EQ(v.realign, 0);
  const SqpOptions t = polishSqpOptions(torque, 0.0, 0.0, 5);
  EXPECT_EQ(t.stationarity_tol, 3e-3);
  EXPECT_EQ(t.converged_change, 1e-4);
  EXPECT_EQ(t.max_iterations, 5);
  EXPECT_EQ(t.far_change, 3e-3);
  EXPECT_EQ(t.accept_stationarity, 0.0);
  EXPECT_EQ(v.far_change, SqpOptions().far_change);
  const SqpOptions given = polishSqpOptions(torque, 1e-5, 1e-7, 60);
  EXPECT_EQ(given.stationarity_tol, 1e-5);
  EXPECT_EQ(given.converged_change, 1e-7);
  EXPECT_EQ(given.accept_stationarity, 3e-3);  // tighter than the torque cost's own
}

TEST(Sqp, StartsItsFirstQpFromASolutionsActiveSet) {
  // What a model file records per training sample (gait::activeConstraints at its solution),
  // and what the polish's first QP starts from.
  const IpoptSolution& at = ipoptSolution();
  const Fixture& s = at.s;
  const gait::SolveResult& ipopt = at.ipopt;
  ASSERT_TRUE(ipopt.converged()) << gait::statusName(ipopt.status);
  const gait::GaitProblem& problem = *at.problem;
  const double tol = 1e-6;
  const std::vector<int> active = gait::activeConstraints(problem, ipopt.x, tol);
  // Each listed constraint is an inequality at the bound its sign names; every other
  // inequality is farther than tol from both of its bounds.
  Eigen::VectorXd gl, gu, xl, xu;
  problem.constraintBounds(gl, gu);
  problem.variableBounds(xl, xu);
  gait::Evaluation e;
  problem.evaluate(ipopt.x, false, e);
  const int m = problem.numConstraints(), n = problem.numVariables();
  std::vector<int> listed(static_cast<std::size_t>(m + n), 0);
  ASSERT_GT(active.size(), 10u);
  for (const int a : active) {
    ASSERT_NE(a, 0);
    const int c = std::abs(a) - 1;
    ASSERT_LT(c, m + n);
    listed[static_cast<std::size_t>(c)] = a > 0 ? 1 : -1;
    const double v = c < m ? e.g[c] : ipopt.x[c - m], lo = c < m ? gl[c] : xl[c - m], hi = c < m ? gu[c] : xu[c - m];
    EXPECT_LT(lo, hi) << "constraint " << c << " is an equality";
    const double bound = a > 0 ? hi : lo;
    EXPECT_LE(std::abs(v - bound), tol * (1.0 + std::abs(bound))) << "constraint " << c;
  }
  int free_rows = 0;
  for (int c = 0; c < m + n; ++c) {
    const double v = c < m ? e.g[c] : ipopt.x[c - m], lo = c < m ? gl[c] : xl[c - m], hi = c < m ? gu[c] : xu[c - m];
    if (lo == hi || listed[static_cast<std::size_t>(c)] != 0) continue;
    ++free_rows;
    EXPECT_GT(std::min(std::abs(v - lo), std::abs(v - hi)), tol * (1.0 + std::min(std::abs(lo), std::abs(hi))))
        << "constraint " << c << " at a bound but not listed";
  }
  EXPECT_GT(free_rows, 100);
  // From a perturbed solution, with that set as the first QP's working set: the same optimum,
  // and a first QP that needs fewer working-set changes than from the rows x0 nearly holds.
  Eigen::VectorXd x0 = ipopt.x;
  for (int i = 0; i < problem.numZ(); ++i) x0[i] += 5e-4 * std::sin(0.7 * i);
  // The polish's decoding of those codes (gait::workingSetOf): every one, in order; a code
  // beyond the problem's rows and bounds (another problem's) left out.
  std::vector<int> codes = active;
  codes.push_back(m + n + 1);
  codes.push_back(-(m + n + 7));
  const std::vector<std::pair<int, int>> hint = gait::workingSetOf(codes, problem);
  ASSERT_EQ(hint.size(), active.size());
  for (std::size_t j = 0; j < active.size(); ++j) {
    EXPECT_EQ(hint[j].first, std::abs(active[j]) - 1);
    EXPECT_EQ(hint[j].second, active[j] > 0 ? 1 : -1);
  }
  SqpOptions options;
  options.feasibility_tol = s.options.constr_viol_tol;
  options.stationarity_tol = 1e-2;
  options.max_total_qp_steps = 100000;
  const SqpResult cold = sqp(problem, x0, options);
  const SqpResult hinted = sqp(problem, x0, options, nullptr, hint);
  ASSERT_TRUE(cold.converged) << historyOf(cold);
  ASSERT_TRUE(hinted.converged) << historyOf(hinted);
  problem.evaluate(hinted.point.x, false, e);
  EXPECT_NEAR(e.cost, ipopt.score.cost, 1e-4 * ipopt.score.cost);
  // (Measured: 28 steps against 547.)
  EXPECT_LT(4 * hinted.history.front().qp_steps, cold.history.front().qp_steps) << historyOf(cold) << historyOf(hinted);
}

TEST(Sqp, HandsOverFromAStartFarFromAnyMinimum) {
  // A seeded start (the nominal step perturbed) is far from feasible and from a minimum: the
  // SQP does not get there in 4 iterations; it stops, says which of its reasons, and leaves a
  // finite point.
  Fixture s;
  const gait::GaitProblem problem(s.m, s.traj, s.cyclic, s.options, {0.8, 0.6}, gait::Cost::kTorque);
  SqpOptions options;
  options.max_iterations = 4;
  const SqpResult r = sqp(problem, gait::drawStart(problem, s.start, 2), options);
  EXPECT_FALSE(r.converged) << historyOf(r);
  const std::vector<std::string> reasons{"max_iterations", "qp_budget", "far_from_minimum", "nonconvex", "hessian",
                                         "qp_infeasible", "qp_steps", "line_search", "short_steps"};
  EXPECT_NE(std::find(reasons.begin(), reasons.end(), r.reason), reasons.end()) << r.reason;
  EXPECT_TRUE(r.point.x.allFinite());
  EXPECT_GT(r.violation, options.feasibility_tol);
}

}  // namespace
}  // namespace gaitsweep::polish
