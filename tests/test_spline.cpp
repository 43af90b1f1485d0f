// B-spline basis, trajectory derivatives and the cyclic subspace.

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "gaitsweep/spline/bspline.hpp"

namespace gaitsweep::spline {
namespace {

const std::vector<int> kLegSwap{3, 4, 5, 0, 1, 2};

TEST(BSpline, BasisIsAPartitionOfUnityAndClamped) {
  const BSpline b(5, 32);
  EXPECT_EQ(b.knots().size(), 38u);
  BasisRow row;
  for (double s = 0.0; s <= 1.0; s += 0.01237) {
    b.basis(s, 3, row);
    double sum = 0.0, d1 = 0.0;
    for (int i = 0; i < row.count; ++i) {
      sum += row.value[0][i];
      d1 += row.value[1][i];
      EXPECT_GE(row.value[0][i], -1e-15);
    }
    EXPECT_NEAR(sum, 1.0, 1e-14) << "s = " << s;
    EXPECT_NEAR(d1, 0.0, 1e-10) << "s = " << s;
  }
  b.basis(0.0, 0, row);
  EXPECT_EQ(row.first, 0);
  EXPECT_DOUBLE_EQ(row.value[0][0], 1.0);
  b.basis(1.0, 0, row);
  EXPECT_EQ(row.first + row.count - 1, 31);
  EXPECT_DOUBLE_EQ(row.value[0][row.count - 1], 1.0);
}

TEST(BSpline, RejectsBadSizes) {
  EXPECT_THROW(BSpline(0, 10), std::invalid_argument);
  EXPECT_THROW(BSpline(5, 5), std::invalid_argument);
  EXPECT_THROW(BSpline(kMaxDegree + 1, 40), std::invalid_argument);
}

class TrajectoryDerivatives : public ::testing::TestWithParam<int> {};

TEST_P(TrajectoryDerivatives, MatchCentralDifferences) {
  const int degree = GetParam();
  const SplineTrajectory traj(BSpline(degree, 20), 6);
  std::mt19937_64 rng(degree);
  std::normal_distribution<double> gauss;
  Eigen::VectorXd p(traj.numParams());
  for (int i = 0; i < p.size(); ++i) p[i] = gauss(rng);
  const double kt = 0.8, h = 1e-6;
  Eigen::Matrix<double, 4, 6> at, plus, minus;
  std::uniform_real_distribution<double> time(0.01, kt - 0.01);
  for (int trial = 0; trial < 50; ++trial) {
    const double t = time(rng);
    traj.evaluate(p, t, kt, 3, at);
    traj.evaluate(p, t + h, kt, 3, plus);
    traj.evaluate(p, t - h, kt, 3, minus);
    for (int k = 0; k < 3; ++k) {
      if (k + 1 > degree) break;
      for (int j = 0; j < 6; ++j) {
        const double fd = (plus(k, j) - minus(k, j)) / (2 * h);
        // A knot between t − h and t + h makes the top derivative kink; skip that case.
        if (k + 1 == degree) continue;
        EXPECT_NEAR(at(k + 1, j), fd, 1e-5 * (1 + std::abs(fd))) << "order " << k + 1;
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Degrees, TrajectoryDerivatives, ::testing::Values(3, 4, 5, 7));

TEST(CyclicSubspace, DimensionIs174ForTheDefaultSpline) {
  const SplineTrajectory traj(BSpline(5, 32), 6);
  EXPECT_EQ(traj.numParams(), 192);
  EXPECT_EQ(CyclicSubspace(traj, kLegSwap, 3).dimension(), 174);
  EXPECT_EQ(CyclicSubspace(traj, kLegSwap, 5).dimension(), 162);
}

class CyclicOrders : public ::testing::TestWithParam<int> {};

TEST_P(CyclicOrders, EveryZGivesAnExactlyCyclicTrajectory) {
  const int orders = GetParam();
  const SplineTrajectory traj(BSpline(5, 32), 6);
  const CyclicSubspace cyclic(traj, kLegSwap, orders);
  std::mt19937_64 rng(99 + orders);
  std::normal_distribution<double> gauss;
  const double kt = 0.73;
  for (int trial = 0; trial < 100; ++trial) {
    Eigen::VectorXd z(cyclic.dimension());
    for (int i = 0; i < z.size(); ++i) z[i] = gauss(rng);
    const Eigen::VectorXd p = cyclic.toP(z);
    Eigen::Matrix<double, 4, 6> start, end;
    traj.evaluate(p, 0.0, kt, 3, start);
    traj.evaluate(p, kt, kt, 3, end);
    // Compare relative to the floating-point floor of evaluating a k-th derivative: the sum
    // of |N_i^(k)| |c_i| (the basis derivatives grow like (n − d)^k), in real time units.
    BasisRow row;
    traj.spline().basis(0.0, 3, row);
    const double pmax = p.cwiseAbs().maxCoeff();
    for (int k = 0; k < orders && k <= 3; ++k) {
      double terms = 0.0;
      for (int i = 0; i < row.count; ++i) terms += std::abs(row.value[k][i]);
      const double scale = std::pow(kt, -k) * terms * pmax;
      for (int j = 0; j < 6; ++j)
        EXPECT_NEAR(end(k, j), start(k, kLegSwap[j]), 1e-12 * scale)
            << "order " << k << " joint " << j;
    }
    // Round trip on the subspace.
    EXPECT_EQ((cyclic.toZ(p) - z).cwiseAbs().maxCoeff(), 0.0);
  }
}

INSTANTIATE_TEST_SUITE_P(Orders, CyclicOrders, ::testing::Values(1, 2, 3, 4, 5));

TEST(CyclicSubspace, AThirdDerivativeIsNotMatchedAtOrderThree) {
  // The subspace is no smaller than it must be: jerk stays free at orders = 3.
  const SplineTrajectory traj(BSpline(5, 32), 6);
  const CyclicSubspace cyclic(traj, kLegSwap, 3);
  Eigen::VectorXd z = Eigen::VectorXd::LinSpaced(cyclic.dimension(), -1.0, 2.0);
  const Eigen::VectorXd p = cyclic.toP(z);
  Eigen::Matrix<double, 4, 6> start, end;
  traj.evaluate(p, 0.0, 1.0, 3, start);
  traj.evaluate(p, 1.0, 1.0, 3, end);
  double jerk_mismatch = 0.0;
  for (int j = 0; j < 6; ++j)
    jerk_mismatch = std::max(jerk_mismatch, std::abs(end(3, j) - start(3, kLegSwap[j])));
  EXPECT_GT(jerk_mismatch, 1e-3);
}

TEST(CyclicSubspace, PIsSparse) {
  const SplineTrajectory traj(BSpline(5, 32), 6);
  const CyclicSubspace cyclic(traj, kLegSwap, 3);
  // Identity rows for 174 free coefficients plus at most 3 entries per eliminated one.
  EXPECT_LE(cyclic.P().nonZeros(), 174 + 18 * 3);
}

TEST(CyclicSubspace, RejectsBadArguments) {
  const SplineTrajectory traj(BSpline(5, 32), 6);
  EXPECT_THROW(CyclicSubspace(traj, {0, 1, 2, 3, 4}, 3), std::invalid_argument);
  EXPECT_THROW(CyclicSubspace(traj, {3, 4, 5, 0, 1, 1}, 3), std::invalid_argument);
  EXPECT_THROW(CyclicSubspace(traj, kLegSwap, 6), std::invalid_argument);
  const CyclicSubspace cyclic(traj, kLegSwap, 3);
  EXPECT_THROW(cyclic.toP(Eigen::VectorXd::Zero(3)), std::invalid_argument);
}

TEST(FixedEndsSubspace, EndsAreTheGivenGaitsAndTheInteriorIsFree) {
  const SplineTrajectory traj(BSpline(5, 32), 6);
  const Eigen::VectorXd a = Eigen::VectorXd::LinSpaced(192, -1.0, 1.0);
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(192, 2.0, 0.5);
  const CyclicSubspace s = CyclicSubspace::withFixedEnds(traj, a, b, 3);
  EXPECT_FALSE(s.cyclic());
  EXPECT_TRUE(CyclicSubspace(traj, kLegSwap, 3).cyclic());
  EXPECT_EQ(s.dimension(), 6 * (32 - 6));
  Eigen::VectorXd z = Eigen::VectorXd::LinSpaced(s.dimension(), 5.0, 7.0);
  const Eigen::VectorXd p = s.toP(z);
  // q, q̇, q̈ at both ends are the given gaits' (the first and last three control points),
  // whatever z is; the jerk is not fixed.
  Eigen::Matrix<double, 4, 6> pa, pb, sa, sb;
  traj.evaluate(p, 0.0, 0.7, 3, sa);
  traj.evaluate(a, 0.0, 0.7, 3, pa);
  traj.evaluate(p, 0.7, 0.7, 3, sb);
  traj.evaluate(b, 0.7, 0.7, 3, pb);
  EXPECT_LT((sa.topRows(3) - pa.topRows(3)).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((sb.topRows(3) - pb.topRows(3)).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_GT((sa.row(3) - pa.row(3)).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_LT((s.toZ(p) - z).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(s.P().nonZeros(), s.dimension());  // a selection
  EXPECT_THROW(CyclicSubspace::withFixedEnds(traj, a.head(10), b, 3), std::invalid_argument);
  EXPECT_THROW(CyclicSubspace::withFixedEnds(traj, a, b, 6), std::invalid_argument);
  EXPECT_THROW(CyclicSubspace::withFixedEnds(SplineTrajectory(BSpline(5, 6), 6), a.head(36), b.head(36), 3),
               std::invalid_argument);
}

}  // namespace
}  // namespace gaitsweep::spline
