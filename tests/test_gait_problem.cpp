// The gait NLP: every block's Jacobian against central differences, the fixed sparsity
// pattern, Ipopt's own derivative checker, status mapping and input checks.

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "gaitsweep/gait/solver.hpp"
#include "gaitsweep/gait/transition.hpp"
#include "test_helpers.hpp"

namespace gaitsweep::gait {
namespace {

using Fixture = testing::GaitFixture;

/// Dense Jacobian from the sparse pattern.
Eigen::MatrixXd denseJacobian(const GaitProblem& p, const Evaluation& e) {
  std::vector<int> rows, cols;
  p.jacobianPattern(rows, cols);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(p.numConstraints(), p.numVariables());
  for (std::size_t k = 0; k < rows.size(); ++k) J(rows[k], cols[k]) += e.jacobian[k];
  return J;
}

/// Central differences (h ≈ ε^(1/3)) of the rows (F, one column per variable) and of the cost.
struct Differences {
  Eigen::MatrixXd F;
  Eigen::VectorXd grad;
};
Differences centralDifferences(const GaitProblem& p, const Eigen::VectorXd& x) {
  Differences d{Eigen::MatrixXd(p.numConstraints(), p.numVariables()), Eigen::VectorXd(p.numVariables())};
  Evaluation plus, minus;
  const double h = 6e-6;
  for (int c = 0; c < p.numVariables(); ++c) {
    Eigen::VectorXd xp = x, xm = x;
    xp[c] += h;
    xm[c] -= h;
    p.evaluate(xp, false, plus);
    p.evaluate(xm, false, minus);
    d.F.col(c) = (plus.g - minus.g) / (2 * h);
    d.grad[c] = (plus.cost - minus.cost) / (2 * h);
  }
  return d;
}

struct FdCase {
  Split split;
  Cost cost;
  double ks, kt;
  std::vector<double> extra = {};  //!< added collocation times
};

class BlockDerivatives : public ::testing::TestWithParam<FdCase> {};

TEST_P(BlockDerivatives, JacobianAndGradientEqualCentralDifferences) {
  Fixture s;
  s.options.split = GetParam().split;
  const GaitProblem p(s.m, s.traj, s.cyclic, s.options, {GetParam().ks, GetParam().kt}, GetParam().cost,
                      GetParam().extra);
  for (const std::uint64_t seed : {3u, 17u}) {
    Eigen::VectorXd x = drawStart(p, s.start, seed);
    // Move the load share off its ramp so that its derivatives are exercised too.
    for (int i = 0; i < p.numW(); ++i) x[p.numZ() + i] = 0.1 + 0.8 * (i + 1.0) / (p.numW() + 1);
    Evaluation e;
    p.evaluate(x, true, e);
    const Eigen::MatrixXd J = denseJacobian(p, e);
    const auto [F, grad] = centralDifferences(p, x);
    // Per block: the worst relative error over its rows.
    std::map<std::string, double> worst;
    for (int r = 0; r < p.numConstraints(); ++r) {
      const double scale = 1.0 + F.row(r).cwiseAbs().maxCoeff();
      const double err = (J.row(r) - F.row(r)).cwiseAbs().maxCoeff() / scale;
      const std::string block = p.rowInfo(r).block;
      worst[block] = std::max(worst[block], err);
    }
    std::set<std::string> expected{"joint_position", "joint_velocity", "posture", "torque",
                                   "contact", "clearance", "liftoff", "planted"};
    if (p.numW() >= 2) expected.insert("load_share");
    for (const std::string& block : expected) {
      ASSERT_TRUE(worst.count(block)) << "block " << block << " wrote no rows";
      EXPECT_LT(worst[block], 1e-6) << "block " << block << " seed " << seed;
    }
    EXPECT_LT((e.gradient - grad).cwiseAbs().maxCoeff() / (1.0 + grad.cwiseAbs().maxCoeff()),
              1e-6)
        << "cost gradient";
    // The pattern covers every structurally non-zero entry.
    EXPECT_LT(((F - J).cwiseAbs().array() > 1e-6 * (1.0 + F.cwiseAbs().maxCoeff())).count(), 1);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BlockDerivatives,
    ::testing::Values(FdCase{Split::kLoadShare, Cost::kVelocity, 0.6, 0.8},
                      FdCase{Split::kLoadShare, Cost::kTorque, 1.0, 0.6},
                      FdCase{Split::kLeastSquares, Cost::kTorque, 0.3, 1.0},
                      FdCase{Split::kLoadShare, Cost::kTorque, 0.6, 0.8, {0.137, 0.5, 0.91}}));

/// A transition between two seeded starts (not optima: any two gaits): 0.4 m / 0.8 s into
/// 0.7 m / 0.65 s.
struct TransitionCase {
  Fixture s;
  GaitProblem from{s.m, s.traj, s.cyclic, s.options, {0.4, 0.8}, Cost::kTorque};
  GaitProblem to{s.m, s.traj, s.cyclic, s.options, {0.7, 0.65}, Cost::kTorque};
  Eigen::VectorXd x_from = drawStart(from, s.start, 5), x_to = drawStart(to, s.start, 6);
  TransitionProblem t{s.m, s.traj, s.options, Cost::kTorque, from.task(), from.splineParameters(x_from),
                      to.task(), to.splineParameters(x_to)};
};

TEST(TransitionProblem, JacobianAndGradientEqualCentralDifferencesWithFixedEnds) {
  const TransitionCase c;
  const GaitProblem& p = c.t.problem();
  ASSERT_FALSE(p.cyclic().cyclic());
  EXPECT_EQ(p.numZ(), 6 * (32 - 6));
  Eigen::VectorXd x = c.t.blendStart(c.x_to.tail(c.to.numW()));
  for (int i = 0; i < p.numW(); ++i) x[p.numZ() + i] = 0.1 + 0.8 * (i + 1.0) / (p.numW() + 1);
  Evaluation e;
  p.evaluate(x, true, e);
  const Eigen::MatrixXd J = denseJacobian(p, e);
  const Differences d = centralDifferences(p, x);
  const double worst = ((J - d.F).cwiseAbs().array() / (1.0 + d.F.cwiseAbs().array())).maxCoeff();
  // The cost of two seeded starts is large (4e5 here), and its differences carry its rounding,
  // about ε|Γ|/h = 1.6e-5 absolute (measured: 1e-6 to 4e-6 at an entry of 0.44, depending on
  // how the compiler fuses multiply-adds), beside gradient entries up to 1e7.
  const double rounding = std::numeric_limits<double>::epsilon() * std::abs(e.cost) / 6e-6;
  const double worst_grad =
      (((e.gradient - d.grad).cwiseAbs().array() - rounding).max(0.0) / (1.0 + e.gradient.cwiseAbs().array())).maxCoeff();
  EXPECT_LT(worst, 1e-6);
  EXPECT_LT(worst_grad, 1e-6);
}

TEST(TransitionProblem, StartsAndEndsInTheGaitsStatesAndLeavesTheirOwnRowsOut) {
  const TransitionCase c;
  const GaitProblem& p = c.t.problem();
  const Eigen::VectorXd x = c.t.blendStart(c.x_to.tail(c.to.numW()));
  const Eigen::VectorXd pt = p.splineParameters(x), pa = c.from.splineParameters(c.x_from),
                        pb = c.to.splineParameters(c.x_to);
  // In real time: the previous gait's start (its own k_t) and the new gait's end.
  Eigen::Matrix<double, 4, 6> a, b, ta, tb;
  c.s.traj.evaluate(pt, 0.0, 0.65, 2, ta);
  c.s.traj.evaluate(pa, 0.0, 0.8, 2, a);
  c.s.traj.evaluate(pt, 0.65, 0.65, 2, tb);
  c.s.traj.evaluate(pb, 0.65, 0.65, 2, b);
  EXPECT_LT((ta.topRows(3) - a.topRows(3)).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((tb.topRows(3) - b.topRows(3)).cwiseAbs().maxCoeff(), 1e-9);
  // No lift-off rows, none in the first or the last collocation interval, planted rows where the
  // new gait's front foot ends.
  const double head = c.s.options.single_support_ratio / c.s.options.collocation_single;
  const double tail = (1.0 - c.s.options.single_support_ratio) / c.s.options.collocation_double;
  for (int r = 0; r < p.numConstraints(); ++r) {
    const GaitProblem::RowInfo info = p.rowInfo(r);
    EXPECT_NE(info.block, "liftoff");
    if (info.knot < 0) continue;
    const double ks = p.knots()[info.knot].s;
    EXPECT_TRUE(ks >= head - 1e-12 && ks <= 1.0 - tail + 1e-12) << info.block << " at s = " << ks;
  }
  EXPECT_TRUE(std::isfinite(p.task().front_x_m));
  EXPECT_NE(p.task().front_x_m, 0.5 * 0.7);  // a seeded start does not land exactly at k_s / 2
  EXPECT_NEAR(p.task().front_x_m, 0.5 * 0.7, 0.1);
  // The joint limits on the control points: a fixed point alone is no row (nothing can move
  // it), and a velocity row of a fixed and a free point has the fixed one's share in its bounds.
  std::map<std::string, int> linear;
  Eigen::VectorXd lo, up;
  p.constraintBounds(lo, up);
  const int n = 32, d = 5;
  const std::vector<double>& knots = c.s.traj.spline().knots();
  for (int r = 0; r < p.numConstraints(); ++r) {
    const GaitProblem::RowInfo info = p.rowInfo(r);
    if (info.knot >= 0) continue;
    const int index = linear[info.block]++;
    if (info.block != "joint_velocity" || index % (n - 1 - 4) != 0) continue;
    // The first row of joint j is its control points 2 → 3 (0 → 1 and 1 → 2 are fixed alone).
    const int j = index / (n - 1 - 4);
    const double f = d / (knots[2 + d + 1] - knots[2 + 1]) / 0.65;
    const double vmax = c.s.m.limits[j].velocity;
    EXPECT_NEAR(up[r], vmax + f * pt[j * n + 2], 1e-9 * vmax) << "joint " << j;
    EXPECT_NEAR(lo[r], -vmax + f * pt[j * n + 2], 1e-9 * vmax) << "joint " << j;
  }
  EXPECT_EQ(linear["joint_position"], 0);
  EXPECT_EQ(linear["joint_velocity"], 6 * (n - 1 - 4));
  EXPECT_THROW(TransitionProblem(c.s.m, c.s.traj, c.s.options, Cost::kTorque, c.from.task(), pa.head(5), c.to.task(), pb),
               std::invalid_argument);
  EXPECT_THROW(c.t.blendStart(Eigen::VectorXd::Zero(1)), std::invalid_argument);
}

TEST(GaitProblem, AddedKnotsCarryTheInequalityRowsOnly) {
  Fixture s;
  const GaitProblem base(s.m, s.traj, s.cyclic, s.options, {0.6, 0.8}, Cost::kVelocity);
  const std::vector<double> extra{0.1234, 0.9};  // one in single support, one in double support
  const GaitProblem more(s.m, s.traj, s.cyclic, s.options, {0.6, 0.8}, Cost::kVelocity, extra);
  EXPECT_EQ(more.knots().size(), base.knots().size() + 2);
  EXPECT_EQ(more.extraTimes(), extra);
  EXPECT_GT(more.numConstraints(), base.numConstraints());
  const Eigen::VectorXd x = drawStart(base, s.start, 3);
  Evaluation a, b;
  base.evaluate(x, true, a);
  more.evaluate(x, true, b);
  EXPECT_EQ(a.cost, b.cost);  // no cost weight: the paper's cost is unchanged
  EXPECT_EQ(a.gradient, b.gradient);
  std::set<std::string> added;
  for (int r = 0; r < more.numConstraints(); ++r) {
    const GaitProblem::RowInfo info = more.rowInfo(r);
    if (info.block == "load_share" || info.block == "joint_position" || info.block == "joint_velocity") continue;
    const Knot& k = more.knots()[info.knot];
    if (k.weight == 0.0 && (k.s == extra[0] || k.s == extra[1])) added.insert(info.block);
  }
  EXPECT_TRUE(added.count("torque"));
  EXPECT_TRUE(added.count("contact"));
  EXPECT_TRUE(added.count("posture"));
  EXPECT_FALSE(added.count("planted"));
  EXPECT_FALSE(added.count("liftoff"));
  const std::vector<double> v = more.knotViolations(x);
  ASSERT_EQ(v.size(), more.knots().size());
  EXPECT_GT(*std::max_element(v.begin(), v.end()), 0.0);
  EXPECT_LE(*std::max_element(v.begin(), v.end()), more.violation(x).max);
  EXPECT_THROW(GaitProblem(s.m, s.traj, s.cyclic, s.options, {0.6, 0.8}, Cost::kVelocity, std::vector<double>{1.0}),
               std::invalid_argument);
  EXPECT_THROW(GaitProblem(s.m, s.traj, s.cyclic, s.options, {0.6, 0.8}, Cost::kVelocity, std::vector<double>{0.0}),
               std::invalid_argument);
}

TEST(GaitProblem, RowsInMapsEveryRowOfTheSameKnotAndNoneOfAnAddedOne) {
  Fixture s;
  const GaitProblem base(s.m, s.traj, s.cyclic, s.options, {0.6, 0.8}, Cost::kVelocity);
  const GaitProblem more(s.m, s.traj, s.cyclic, s.options, {0.6, 0.8}, Cost::kVelocity,
                         std::vector<double>{0.1234, 0.9});
  const std::vector<int> map = more.rowsIn(base);
  ASSERT_EQ(static_cast<int>(map.size()), more.numConstraints());
  const Eigen::VectorXd x = drawStart(base, s.start, 3);
  Evaluation a, b;
  base.evaluate(x, false, a);
  more.evaluate(x, false, b);
  int unmapped = 0;
  for (int r = 0; r < more.numConstraints(); ++r) {
    const GaitProblem::RowInfo info = more.rowInfo(r);
    if (map[r] < 0) {
      ++unmapped;
      ASSERT_GE(info.knot, 0) << "a linear row went unmapped";
      EXPECT_EQ(more.knots()[info.knot].weight, 0.0) << "row " << r << " of an original knot went unmapped";
      continue;
    }
    const GaitProblem::RowInfo from = base.rowInfo(map[r]);
    EXPECT_EQ(info.block, from.block);
    EXPECT_EQ(info.row_in_block, from.row_in_block);
    EXPECT_EQ(b.g[r], a.g[map[r]]) << "row " << r;  // the same row: the same value at any x
  }
  EXPECT_EQ(unmapped, more.numConstraints() - base.numConstraints());
  const std::vector<int> back = base.rowsIn(more);  // every base row is in the refined problem
  EXPECT_EQ(std::count(back.begin(), back.end(), -1), 0);
}

TEST(GaitProblem, SparsityPatternIsIndependentOfX) {
  Fixture s;
  const GaitProblem p(s.m, s.traj, s.cyclic, s.options, {0.6, 0.8}, Cost::kVelocity);
  std::vector<int> rows0, cols0, rows1, cols1;
  p.jacobianPattern(rows0, cols0);
  ASSERT_EQ(static_cast<int>(rows0.size()), p.jacobianNonZeros());
  Evaluation e;
  for (const std::uint64_t seed : {1u, 2u, 3u}) {
    p.evaluate(drawStart(p, s.start, seed), true, e);
    ASSERT_EQ(e.jacobian.size(), p.jacobianNonZeros());
    p.jacobianPattern(rows1, cols1);
    EXPECT_EQ(rows0, rows1);
    EXPECT_EQ(cols0, cols1);
  }
  // Sparse indeed: far fewer entries than a dense Jacobian.
  EXPECT_LT(p.jacobianNonZeros(), p.numConstraints() * p.numVariables() / 4);
}

/// Row by row, each row's columns strictly ascending: the compressed rows themselves (the
/// polish's SQP reads the pattern as its Jacobian's storage).
::testing::AssertionResult inCompressedRowOrder(const GaitProblem& p) {
  std::vector<int> rows, cols;
  p.jacobianPattern(rows, cols);
  for (std::size_t k = 0; k < rows.size(); ++k) {
    if (rows[k] < 0 || rows[k] >= p.numConstraints() || cols[k] < 0 || cols[k] >= p.numVariables())
      return ::testing::AssertionFailure() << "entry " << k << " (" << rows[k] << ", " << cols[k] << ") is outside";
    if (k > 0 && (rows[k] < rows[k - 1] || (rows[k] == rows[k - 1] && cols[k] <= cols[k - 1])))
      return ::testing::AssertionFailure() << "entry " << k << " (" << rows[k] << ", " << cols[k] << ") follows ("
                                           << rows[k - 1] << ", " << cols[k - 1] << ")";
  }
  return ::testing::AssertionSuccess();
}

TEST(GaitProblem, JacobianPatternIsInCompressedRowOrder) {
  Fixture s;
  EXPECT_TRUE(inCompressedRowOrder(GaitProblem(s.m, s.traj, s.cyclic, s.options, {0.6, 0.8}, Cost::kVelocity)));
  EXPECT_TRUE(inCompressedRowOrder(
      GaitProblem(s.m, s.traj, s.cyclic, s.options, {0.6, 0.8}, Cost::kTorque, std::vector<double>{0.137, 0.5, 0.91})));
  EXPECT_TRUE(inCompressedRowOrder(GaitProblem(s.m, s.traj, s.cyclic, s.options, {0.6, 0.8}, Cost::kVelocity, 0.001)));
  ProblemOptions least = s.options;
  least.split = Split::kLeastSquares;
  EXPECT_TRUE(inCompressedRowOrder(GaitProblem(s.m, s.traj, s.cyclic, least, {0.3, 1.0}, Cost::kTorque)));
  const TransitionCase c;
  EXPECT_TRUE(inCompressedRowOrder(c.t.problem()));
}

TEST(GaitProblem, IpoptDerivativeCheckerFindsNoErrors) {
  Fixture s;
  const GaitProblem p(s.m, s.traj, s.cyclic, s.options, {0.6, 0.8}, Cost::kVelocity);
  const Eigen::VectorXd x = drawStart(p, s.start, 5);
  std::string report;
  // First order (Ipopt's forward differences; its second-order check is slow on 182
  // variables, and HessianEqualsDifferencesOfTheLagrangianGradient covers the Hessian).
  EXPECT_EQ(ipoptDerivativeCheck(p, x, false, 1e-8, 1e-4, &report), 0) << report.substr(0, 4000);
  // The checker is not blind: a tolerance below forward-difference noise flags entries.
  EXPECT_GT(ipoptDerivativeCheck(p, x, false, 1e-8, 1e-12), 0);
}

TEST(GaitProblem, HessianEqualsDifferencesOfTheLagrangianGradient) {
  Fixture s;
  const GaitProblem p(s.m, s.traj, s.cyclic, s.options, {0.5, 0.9}, Cost::kTorque);
  const Eigen::VectorXd x = drawStart(p, s.start, 9);
  Eigen::VectorXd lambda = Eigen::VectorXd::LinSpaced(p.numConstraints(), -1.0, 1.0);
  const double sigma = 0.7;
  Eigen::VectorXd values;
  p.hessian(x, sigma, lambda.data(), values);
  std::vector<int> rows, cols;
  p.hessianPattern(rows, cols);
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(p.numVariables(), p.numVariables());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    H(rows[k], cols[k]) += values[k];
    if (rows[k] != cols[k]) H(cols[k], rows[k]) += values[k];
  }
  // Central differences of ∇(σΓ + λᵀg) from the AD Jacobian.
  const auto gradL = [&](const Eigen::VectorXd& xx) {
    Evaluation e;
    p.evaluate(xx, true, e);
    Eigen::VectorXd g = sigma * e.gradient;
    std::vector<int> r, c;
    p.jacobianPattern(r, c);
    for (std::size_t k = 0; k < r.size(); ++k) g[c[k]] += lambda[r[k]] * e.jacobian[k];
    return g;
  };
  const double h = 1e-5;
  double worst = 0.0;
  for (int c = 0; c < p.numVariables(); c += 7) {
    Eigen::VectorXd xp = x, xm = x;
    xp[c] += h;
    xm[c] -= h;
    const Eigen::VectorXd col = (gradL(xp) - gradL(xm)) / (2 * h);
    worst = std::max(worst, (H.col(c) - col).cwiseAbs().maxCoeff() / (1.0 + col.cwiseAbs().maxCoeff()));
  }
  EXPECT_LT(worst, 1e-4);
}

TEST(GaitProblem, HessianPartsAreTheMultipliersFreePartAndWeightToTheSameHessian) {
  // The parts at x, weighted with σ and any multipliers, are the Hessian at x for them: the
  // parts hold nothing of the multipliers they were not taken with (a solve reuses one set
  // of parts with the multipliers of several iterations).
  Fixture s;
  for (const Cost cost : {Cost::kVelocity, Cost::kTorque}) {
    const GaitProblem p(s.m, s.traj, s.cyclic, s.options, {0.5, 0.9}, cost);
    const Eigen::VectorXd x = drawStart(p, s.start, 9);
    HessianParts parts;
    p.hessianParts(x, parts);
    ASSERT_EQ(parts.x, x);
    const Eigen::VectorXd y1 = Eigen::VectorXd::LinSpaced(p.numConstraints(), -1.0, 1.0);
    const Eigen::VectorXd y2 = Eigen::VectorXd::LinSpaced(p.numConstraints(), 2.0, -0.5).cwiseProduct(y1);
    Eigen::VectorXd direct, weighted;
    for (const auto& [sigma, y] : {std::pair{0.7, y1}, std::pair{1.3, y2}}) {
      p.hessian(x, sigma, y.data(), direct);
      p.hessian(parts, sigma, y.data(), weighted);
      EXPECT_EQ(direct, weighted) << costName(cost);
    }
    // They differ where they should: other multipliers, another Hessian.
    p.hessian(parts, 0.7, y2.data(), weighted);
    p.hessian(x, 0.7, y1.data(), direct);
    EXPECT_GT((direct - weighted).cwiseAbs().maxCoeff(), 1e-6) << costName(cost);
    // The cost's share and the constraints' add up, also with multipliers at a few rows only
    // (an active-set method's).
    Eigen::VectorXd few = Eigen::VectorXd::Zero(p.numConstraints()), cost_part, rows_part;
    for (const int r : {3, p.numConstraints() / 2, p.numConstraints() - 5}) few[r] = 0.5 + 0.01 * r;
    const Eigen::VectorXd none = Eigen::VectorXd::Zero(p.numConstraints());
    p.hessian(parts, 0.7, few.data(), weighted);
    p.hessian(parts, 0.7, none.data(), cost_part);
    p.hessian(parts, 0.0, few.data(), rows_part);
    EXPECT_LE((weighted - cost_part - rows_part).cwiseAbs().maxCoeff(), 1e-9 * (1.0 + weighted.cwiseAbs().maxCoeff()))
        << costName(cost);
    EXPECT_GT(rows_part.cwiseAbs().maxCoeff(), 0.0) << costName(cost);
  }
  // Parts of another problem (other knots) are refused.
  const GaitProblem other(s.m, s.traj, s.cyclic, s.options, {0.5, 0.9}, Cost::kVelocity, std::vector<double>{0.3});
  HessianParts parts;
  other.hessianParts(drawStart(other, s.start, 9), parts);
  const GaitProblem p(s.m, s.traj, s.cyclic, s.options, {0.5, 0.9}, Cost::kVelocity);
  Eigen::VectorXd values;
  const Eigen::VectorXd y = Eigen::VectorXd::Zero(p.numConstraints());
  EXPECT_THROW(p.hessian(parts, 1.0, y.data(), values), std::invalid_argument);
}

TEST(GaitProblem, NeededHessianPartsGiveTheSameHessianWithDifferencesOnlyWhereMultipliersAre) {
  // An active-set method weights few rows: the velocity cost's knots without a multiplier need
  // no differences (their cost's Hessian is exact), the others get theirs once a multiplier
  // reaches them, and the Hessian is the one of all parts. The torque cost needs every knot's.
  Fixture s;
  for (const Cost cost : {Cost::kVelocity, Cost::kTorque}) {
    const GaitProblem p(s.m, s.traj, s.cyclic, s.options, {0.5, 0.9}, cost, std::vector<double>{0.37});
    const Eigen::VectorXd x = drawStart(p, s.start, 9);
    const Eigen::VectorXd none = Eigen::VectorXd::Zero(p.numConstraints());
    Eigen::VectorXd few = none;
    for (const int r : {3, p.numConstraints() / 2, p.numConstraints() - 5}) few[r] = 0.5 + 0.01 * r;
    HessianParts all, needed;
    p.hessianParts(x, all);
    p.neededHessianParts(x, needed, none.data());
    ASSERT_EQ(needed.knots.size(), all.knots.size());
    const auto taken = [&] {
      int n = 0;
      for (const HessianParts::Knot& k : needed.knots) n += k.differences.size() > 0;
      return n;
    };
    const int weighted_knots = [&] {
      int n = 0;
      for (std::size_t i = 0; i < p.knots().size(); ++i) n += p.knots()[i].weight != 0.0;
      return n;
    }();
    EXPECT_EQ(taken(), cost == Cost::kVelocity ? 0 : weighted_knots) << costName(cost);
    Eigen::VectorXd from_all, from_needed;
    p.hessian(all, 0.7, none.data(), from_all);
    p.hessian(needed, 0.7, none.data(), from_needed);
    EXPECT_LE((from_all - from_needed).cwiseAbs().maxCoeff(), 1e-6 * (1.0 + from_all.cwiseAbs().maxCoeff()))
        << costName(cost);
    // Multipliers at rows of knots without differences: refused until they are completed.
    if (cost == Cost::kVelocity) {
      EXPECT_THROW(p.hessian(needed, 0.7, few.data(), from_needed), std::invalid_argument);
    }
    p.completeHessianParts(needed, few.data());
    EXPECT_GT(taken(), cost == Cost::kVelocity ? 0 : weighted_knots - 1) << costName(cost);
    if (cost == Cost::kVelocity) {
      EXPECT_LE(taken(), 3);
    }
    p.hessian(all, 0.7, few.data(), from_all);
    p.hessian(needed, 0.7, few.data(), from_needed);
    EXPECT_LE((from_all - from_needed).cwiseAbs().maxCoeff(), 1e-6 * (1.0 + from_all.cwiseAbs().maxCoeff()))
        << costName(cost);
  }
}

TEST(GaitProblem, HessianPartsOfARefinedProblemReuseTheSharedKnotsAndDifferenceTheAddedOnes) {
  // A refinement round's problem has the last round's knots and some added ones: its parts
  // taken from the last round's parts are the ones it takes itself at the same x, knot for
  // knot, and at another x the added knots are differenced there, the shared ones kept.
  Fixture s;
  for (const Cost cost : {Cost::kVelocity, Cost::kTorque}) {
    const GaitProblem base(s.m, s.traj, s.cyclic, s.options, {0.6, 0.8}, cost);
    const GaitProblem more(s.m, s.traj, s.cyclic, s.options, {0.6, 0.8}, cost, std::vector<double>{0.1234, 0.9});
    const Eigen::VectorXd x = drawStart(base, s.start, 3), y = drawStart(base, s.start, 4);
    HessianParts from, reused, own, at_y;
    base.hessianParts(x, from);
    more.hessianParts(x, own);
    more.hessianParts(x, reused, base, from);
    ASSERT_EQ(reused.knots.size(), more.knots().size());
    for (std::size_t i = 0; i < own.knots.size(); ++i) {
      EXPECT_EQ(reused.knots[i].directions, own.knots[i].directions) << "knot " << i;
      EXPECT_EQ(reused.knots[i].differences, own.knots[i].differences) << "knot " << i;
    }
    more.hessianParts(y, at_y);
    more.hessianParts(y, reused, base, from);
    int kept = 0, fresh = 0;
    for (std::size_t i = 0; i < more.knots().size(); ++i) {
      const bool added = more.knots()[i].weight == 0.0 && (more.knots()[i].s == 0.1234 || more.knots()[i].s == 0.9);
      if (added) {
        EXPECT_EQ(reused.knots[i].differences, at_y.knots[i].differences) << "added knot " << i;
        ++fresh;
      } else {
        EXPECT_EQ(reused.knots[i].differences, own.knots[i].differences) << "shared knot " << i;
        ++kept;
      }
    }
    EXPECT_EQ(fresh, 2);
    EXPECT_EQ(kept, static_cast<int>(base.knots().size()));
    // The Hessian from the reused parts weights like any other.
    const Eigen::VectorXd mult = Eigen::VectorXd::LinSpaced(more.numConstraints(), -1.0, 1.0);
    Eigen::VectorXd a, b;
    more.hessian(own, 0.7, mult.data(), a);
    more.hessianParts(x, reused, base, from);
    more.hessian(reused, 0.7, mult.data(), b);
    EXPECT_EQ(a, b) << costName(cost);
  }
  Fixture t;
  const GaitProblem base(t.m, t.traj, t.cyclic, t.options, {0.6, 0.8}, Cost::kVelocity);
  const GaitProblem more(t.m, t.traj, t.cyclic, t.options, {0.6, 0.8}, Cost::kVelocity, std::vector<double>{0.5});
  HessianParts wrong, out;
  more.hessianParts(drawStart(more, t.start, 1), wrong);  // parts of `more`, given as `base`'s
  EXPECT_THROW(more.hessianParts(drawStart(more, t.start, 1), out, base, wrong), std::invalid_argument);
}

TEST(SolveStatus, EveryIpoptReturnCodeMapsToANamedStatus) {
  const int codes[] = {0, 1, 2, 3, 4, 5, 6, -1, -2, -3, -4, -10, -11, -12, -13, -100, -101, -102, -199};
  std::set<std::string> names;
  for (const int c : codes) names.insert(statusName(statusFromIpopt(c)));
  EXPECT_EQ(std::string(statusName(statusFromIpopt(0))), "success");
  EXPECT_EQ(std::string(statusName(statusFromIpopt(-1))), "max_iterations");
  EXPECT_EQ(std::string(statusName(statusFromIpopt(2))), "infeasible");
  EXPECT_EQ(names.size(), 18u);  // Unrecoverable and NonIpopt exceptions share "exception"
  EXPECT_EQ(std::string(statusName(statusFromIpopt(12345))), "internal_error");
}

TEST(GaitProblem, RejectsOutOfRangeTasksAndBadNames) {
  Fixture s;
  EXPECT_THAT([&] { GaitProblem(s.m, s.traj, s.cyclic, s.options, {-0.1, 0.8}, Cost::kVelocity); },
              ::testing::ThrowsMessage<std::invalid_argument>(::testing::HasSubstr("ks")));
  EXPECT_THAT([&] { GaitProblem(s.m, s.traj, s.cyclic, s.options, {0.5, 5.0}, Cost::kVelocity); },
              ::testing::ThrowsMessage<std::invalid_argument>(::testing::HasSubstr("kt")));
  EXPECT_THAT([] { parseCost("energy"); },
              ::testing::ThrowsMessage<std::invalid_argument>(::testing::HasSubstr("velocity, torque")));
  EXPECT_THROW(parseSplit("magic"), std::invalid_argument);
  EXPECT_THROW(parseHessian("bfgs"), std::invalid_argument);
}

TEST(GaitProblem, TheNominalStartViolatesWhatTheOptimizerMustFix) {
  Fixture s;
  const GaitProblem p(s.m, s.traj, s.cyclic, s.options, {0.8, 0.7}, Cost::kVelocity);
  const Score start = score(p, drawStart(p, s.start, 1));
  EXPECT_GT(start.max_violation, 1e-3);
  EXPECT_GE(start.max_violation_dense, start.max_violation * 0.5);
}

}  // namespace
}  // namespace gaitsweep::gait
