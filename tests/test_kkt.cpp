// The condensed KKT solver: solutions and inertia against dense Eigen on matrices shaped as
// Ipopt's augmented system (variables, slacks, inequality and equality multipliers), delayed
// pivots, singular matrices, storage requests, the MA27 calling convention as Ipopt uses it,
// and the gait NLP solved through it against MUMPS.

#include <algorithm>
#include <cmath>
#include <random>
#include <tuple>
#include <utility>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "gaitsweep/gait/solver.hpp"
#include "gaitsweep/kkt/condensed.hpp"
#include "gaitsweep/kkt/ma27.hpp"
#include "test_helpers.hpp"

extern "C" {
void ma27id_(int* icntl, double* cntl);
void ma27ad_(int* n, int* nz, const int* irn, const int* icn, int* iw, int* liw, int* ikeep, int* iw1, int* nsteps,
             int* iflag, int* icntl, double* cntl, int* info, double* ops);
void ma27bd_(int* n, int* nz, const int* irn, const int* icn, double* a, int* la, int* iw, int* liw, int* ikeep,
             int* nsteps, int* maxfrt, int* iw1, int* icntl, double* cntl, int* info);
void ma27cd_(int* n, double* a, int* la, int* iw, int* liw, double* w, int* maxfrt, double* rhs, int* iw1, int* nsteps,
             int* icntl, double* cntl);
}

namespace gaitsweep::kkt {
namespace {

/// A symmetric matrix in triplets (1-based), built entry by entry, with its dense copy.
struct Matrix {
  int n = 0;
  std::vector<int> row, col;
  std::vector<double> value;
  Eigen::MatrixXd dense;

  explicit Matrix(int order) : n(order), dense(Eigen::MatrixXd::Zero(order, order)) {}
  void add(int i, int j, double v) {
    row.push_back(i + 1);
    col.push_back(j + 1);
    value.push_back(v);
    dense(i, j) += v;
    if (i != j) dense(j, i) += v;
  }
  Triplets pattern() const { return {n, static_cast<std::int64_t>(row.size()), row.data(), col.data(), 1}; }
};

/// Ipopt's augmented system [W + Dx, 0, Jcᵀ, Jdᵀ; 0, Ds, 0, −I; Jc, 0, −δ, 0; Jd, −I, 0, −δ]
/// with nx variables, md inequality rows (slacks) and mc equality rows, each Jacobian row
/// touching `band` neighbouring variables. Ds spans 10^±slack_decades. Entries go in either
/// triangle, some split into two duplicates.
Matrix augmented(int nx, int md, int mc, int band, double slack_decades, double delta, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int n = nx + md + mc + md;
  Matrix m(n);
  const int s0 = nx, yc0 = nx + md, yd0 = nx + md + mc;
  for (int i = 0; i < nx; ++i)
    for (int j = std::max(0, i - 3); j <= i; ++j) {
      const double v = i == j ? 2.0 + u(rng) : 0.5 * u(rng);
      if ((i + j) % 5 == 0) {
        m.add(i, j, 0.5 * v);  // a duplicate, summed
        m.add(j, i, 0.5 * v);  // and the other triangle
      } else {
        m.add(i, j, v);
      }
    }
  const auto jacobianRow = [&](int y, int r) {
    const int first = (r * 7) % std::max(1, nx - band + 1);
    for (int b = 0; b < band; ++b) m.add(y, first + b, u(rng));
  };
  for (int r = 0; r < md; ++r) {
    m.add(s0 + r, s0 + r, std::pow(10.0, slack_decades * u(rng)));
    m.add(yd0 + r, s0 + r, -1.0);
    m.add(yd0 + r, yd0 + r, -delta);
    jacobianRow(yd0 + r, r);
  }
  for (int r = 0; r < mc; ++r) {
    m.add(yc0 + r, yc0 + r, -delta);
    jacobianRow(yc0 + r, md + r);
  }
  return m;
}

struct Solved {
  FactorResult factor;
  Eigen::VectorXd x;
};

Solved factorAndSolve(const Matrix& m, const Eigen::VectorXd& b, double pivtol = 1e-8) {
  const Analysis a = analyse(m.pattern());
  std::vector<double> storage(static_cast<std::size_t>(a.doubles) * 3 + m.value.size());
  std::vector<int> ints(static_cast<std::size_t>(a.ints) * 3);
  std::copy(m.value.begin(), m.value.end(), storage.begin());  // the values sit where the factor goes
  Solved s;
  const Storage out{storage.data(), static_cast<std::int64_t>(storage.size()), ints.data(),
                    static_cast<std::int64_t>(ints.size())};
  s.factor = factorize(m.pattern(), storage.data(), a.role.data(), pivtol, out);
  s.x = b;
  std::vector<double> work(m.n);
  if (s.factor.status == FactorResult::kOk) solve(out, s.x.data(), work.data());
  return s;
}

int negativeEigenvalues(const Eigen::MatrixXd& A) {
  const Eigen::VectorXd ev = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(A).eigenvalues();
  return static_cast<int>((ev.array() < 0.0).count());
}

TEST(CondensedKkt, SolvesIpoptsAugmentedSystemAndCountsItsNegativeEigenvalues) {
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const Matrix m = augmented(30, 80, 6, 6, 3.0, seed % 2 ? 0.0 : 1e-8, seed);
    const Eigen::VectorXd b = Eigen::VectorXd::Random(m.n);
    const Solved s = factorAndSolve(m, b);
    ASSERT_EQ(s.factor.status, FactorResult::kOk) << "seed " << seed;
    EXPECT_EQ(s.factor.negative, negativeEigenvalues(m.dense)) << "seed " << seed;
    const double residual = (m.dense * s.x - b).norm() / (m.dense.norm() * s.x.norm() + b.norm());
    EXPECT_LT(residual, 1e-12) << "seed " << seed;
    // The slacks and inequality multipliers were eliminated: the dense part is the variables,
    // the equality multipliers (their zero pivots cannot stand alone) and few others.
    EXPECT_LE(s.factor.dense, 30 + 6 + 10) << "seed " << seed;
  }
}

TEST(CondensedKkt, AnIndefiniteHessianGivesTheInertiaIpoptCorrects) {
  Matrix m = augmented(20, 40, 4, 5, 2.0, 0.0, 9);
  m.add(3, 3, -50.0);  // W no longer positive definite on the null space of J
  const Solved s = factorAndSolve(m, Eigen::VectorXd::Ones(m.n));
  ASSERT_EQ(s.factor.status, FactorResult::kOk);
  EXPECT_EQ(s.factor.negative, negativeEigenvalues(m.dense));
  EXPECT_GT(s.factor.negative, 40 + 4);  // more than one per constraint row
}

TEST(CondensedKkt, PivotsThatFailTheThresholdJoinTheDensePartAndTheSolutionStaysExact) {
  // Slacks over 10^±8: active rows' pairs grow by 1e8 and are delayed at pivtol 1e-4.
  const Matrix m = augmented(25, 60, 3, 6, 8.0, 0.0, 3);
  const Eigen::VectorXd b = Eigen::VectorXd::Random(m.n);
  const Solved strict = factorAndSolve(m, b, 1e-4), loose = factorAndSolve(m, b, 1e-12);
  ASSERT_EQ(strict.factor.status, FactorResult::kOk);
  ASSERT_EQ(loose.factor.status, FactorResult::kOk);
  EXPECT_GT(strict.factor.delayed, loose.factor.delayed);
  EXPECT_GT(strict.factor.dense, loose.factor.dense);
  EXPECT_EQ(strict.factor.negative, negativeEigenvalues(m.dense));
  const Eigen::VectorXd exact = m.dense.fullPivLu().solve(b);
  EXPECT_LT((strict.x - exact).norm() / exact.norm(), 1e-8);
}

TEST(CondensedKkt, TheMergedPatternIsReusedOnlyForTheSameTriplets) {
  // Two matrices of one order and entry count whose patterns differ in one entry, factored
  // in turn: each must be solved as itself, not with the other's merged pattern.
  const Matrix a = augmented(12, 30, 2, 4, 2.0, 0.0, 21);
  Matrix b(a.n);
  for (std::size_t k = 0; k < a.value.size(); ++k) {
    int i = a.row[k] - 1, j = a.col[k] - 1;
    if (k + 1 == a.value.size()) j = (j + 1) % i;  // the last entry, an equality row's, moves
    b.add(i, j, a.value[k]);
  }
  const Eigen::VectorXd rhs = Eigen::VectorXd::Random(a.n);
  for (int round = 0; round < 2; ++round)
    for (const Matrix* m : {&a, static_cast<const Matrix*>(&b)}) {
      const Solved s = factorAndSolve(*m, rhs);
      ASSERT_EQ(s.factor.status, FactorResult::kOk);
      EXPECT_LT((m->dense * s.x - rhs).norm(), 1e-10 * rhs.norm() * m->dense.norm()) << (m == &a ? "a" : "b");
    }
}

TEST(CondensedKkt, OnePatternFactoredWithOtherValuesAndOtherAcceptedBlocksIsSolvedAsItself) {
  // The structure of a factor is kept between calls while the pattern and the accepted pivot
  // blocks stay the same. Here one pattern gets three sets of values: b perturbs a (mostly the
  // same blocks accepted), c spreads the slacks over 10^±8 (more blocks delayed), then a again.
  const Matrix a = augmented(25, 60, 3, 6, 3.0, 0.0, 3), c = augmented(25, 60, 3, 6, 8.0, 0.0, 3);
  ASSERT_EQ(a.row, c.row);
  ASSERT_EQ(a.col, c.col);
  Matrix perturbed(a.n);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.9, 1.1);
  for (std::size_t k = 0; k < a.value.size(); ++k)
    perturbed.add(a.row[k] - 1, a.col[k] - 1, a.value[k] * u(rng));
  const Matrix& b = perturbed;
  const Eigen::VectorXd rhs = Eigen::VectorXd::Random(a.n);
  int delayed_a = -1, delayed_c = -1, dense_a = -1, dense_c = -1;
  for (const Matrix* m : {&a, &b, &c, &a, &c}) {
    const char* name = m == &a ? "a" : m == &b ? "b" : "c";
    const Solved s = factorAndSolve(*m, rhs, 1e-4);
    ASSERT_EQ(s.factor.status, FactorResult::kOk) << name;
    EXPECT_EQ(s.factor.negative, negativeEigenvalues(m->dense)) << name;
    const Eigen::VectorXd exact = m->dense.fullPivLu().solve(rhs);
    EXPECT_LT((s.x - exact).norm() / exact.norm(), 1e-8) << name;
    if (m == &a) std::tie(delayed_a, dense_a) = std::make_pair(s.factor.delayed, s.factor.dense);
    if (m == &c) std::tie(delayed_c, dense_c) = std::make_pair(s.factor.delayed, s.factor.dense);
  }
  EXPECT_GT(delayed_c, delayed_a);
  EXPECT_GT(dense_c, dense_a);  // c's delayed blocks are in its dense part, not a's plan
}

TEST(CondensedKkt, AZeroRowIsSingularWithItsRank) {
  Matrix m = augmented(10, 20, 0, 4, 1.0, 0.0, 5);
  Matrix z(m.n + 1);  // the same plus an index whose row and diagonal are zero
  for (std::size_t k = 0; k < m.value.size(); ++k) z.add(m.row[k] - 1, m.col[k] - 1, m.value[k]);
  z.add(m.n, m.n, 0.0);
  const Solved s = factorAndSolve(z, Eigen::VectorXd::Ones(z.n));
  EXPECT_EQ(s.factor.status, FactorResult::kSingular);
  EXPECT_EQ(s.factor.rank, z.n - 1);
}

TEST(CondensedKkt, TooLittleStorageAsksForWhatItNeeds) {
  const Matrix m = augmented(12, 30, 2, 4, 2.0, 0.0, 7);
  const Analysis a = analyse(m.pattern());
  std::vector<double> values(m.value);
  std::vector<int> ints(static_cast<std::size_t>(a.ints));
  FactorResult r = factorize(m.pattern(), m.value.data(), a.role.data(), 1e-8,
                             {values.data(), static_cast<std::int64_t>(values.size()), ints.data(),
                              static_cast<std::int64_t>(ints.size())});
  ASSERT_EQ(r.status, FactorResult::kNeedDoubles);
  EXPECT_GT(r.need, static_cast<std::int64_t>(values.size()));
  std::vector<int> few(8);
  r = factorize(m.pattern(), m.value.data(), a.role.data(), 1e-8,
                {values.data(), static_cast<std::int64_t>(values.size()), few.data(), 8});
  ASSERT_EQ(r.status, FactorResult::kNeedInts);
  EXPECT_GT(r.need, 8);
}

TEST(CondensedKkt, AnIndexOutsideTheMatrixIsRejected) {
  const int row[] = {1, 3}, col[] = {1, 1};
  EXPECT_THROW(analyse({2, 2, row, col, 1}), std::invalid_argument);
}

TEST(CondensedKkt, TheMa27CallingConventionAsIpoptUsesIt) {
  ASSERT_EQ(gaitsweep_kkt_ma27_available(), 1);
  Matrix m = augmented(16, 40, 3, 5, 3.0, 0.0, 11);
  int n = m.n, nz = static_cast<int>(m.value.size());
  int icntl[30], info[20], nsteps = 0, iflag = 0, maxfrt = 0;
  double cntl[5], ops = 0.0;
  ma27id_(icntl, cntl);
  std::vector<int> ikeep(3 * n), iw1(2 * n), iw(2 * (2 * nz + 3 * n + 1));
  int liw = static_cast<int>(iw.size());
  ma27ad_(&n, &nz, m.row.data(), m.col.data(), iw.data(), &liw, ikeep.data(), iw1.data(), &nsteps, &iflag, icntl,
          cntl, info, &ops);
  ASSERT_EQ(info[0], 0);
  // Deliberately short of what MA27AD recommends: MA27BD asks for more (−4 / −3, size in
  // INFO(2)), and Ipopt re-allocates and calls again.
  int la = std::max(nz, info[4] / 4), attempts = 0;
  liw = info[5];
  std::vector<double> a;
  cntl[0] = 1e-8;
  do {
    a.assign(static_cast<std::size_t>(la), 0.0);
    iw.assign(static_cast<std::size_t>(liw), 0);
    std::copy(m.value.begin(), m.value.end(), a.begin());
    ma27bd_(&n, &nz, m.row.data(), m.col.data(), a.data(), &la, iw.data(), &liw, ikeep.data(), &nsteps, &maxfrt,
            iw1.data(), icntl, cntl, info);
    if (info[0] == -4) la = info[1];
    if (info[0] == -3) liw = info[1];
  } while ((info[0] == -3 || info[0] == -4) && ++attempts < 4);
  ASSERT_EQ(info[0], 0);
  EXPECT_EQ(info[14], negativeEigenvalues(m.dense));
  ASSERT_GE(maxfrt, n);
  const Eigen::VectorXd b = Eigen::VectorXd::Random(n);
  Eigen::VectorXd x = b;
  std::vector<double> w(static_cast<std::size_t>(maxfrt));
  ma27cd_(&n, a.data(), &la, iw.data(), &liw, w.data(), &maxfrt, x.data(), iw1.data(), &nsteps, icntl, cntl);
  EXPECT_LT((m.dense * x - b).norm(), 1e-10 * b.norm() * m.dense.norm());
}

TEST(CondensedKkt, TheGaitNlpConvergesToTheSameOptimumAsWithMumps) {
  testing::GaitFixture s;
  for (const gait::Cost cost : {gait::Cost::kVelocity, gait::Cost::kTorque}) {
    gait::ProblemOptions condensed = s.options, mumps = s.options;
    condensed.linear_solver = gait::LinearSolver::kCondensed;
    mumps.linear_solver = gait::LinearSolver::kMumps;
    const gait::GaitProblem pc(s.m, s.traj, s.cyclic, condensed, {0.6, 0.8}, cost);
    const gait::GaitProblem pm(s.m, s.traj, s.cyclic, mumps, {0.6, 0.8}, cost);
    const gait::SolveResult rc = gait::solve(pc, s.start, 1), rm = gait::solve(pm, s.start, 1);
    ASSERT_EQ(rc.status, gait::SolveStatus::kSuccess) << gait::costName(cost);
    ASSERT_EQ(rm.status, gait::SolveStatus::kSuccess) << gait::costName(cost);
    EXPECT_NEAR(rc.score.cost, rm.score.cost, 1e-4 * rm.score.cost) << gait::costName(cost);
    EXPECT_LE(rc.score.max_violation_dense, condensed.dense_tol);
    EXPECT_LT((rc.x - rm.x).lpNorm<Eigen::Infinity>(), 1e-2) << gait::costName(cost);
  }
}

}  // namespace
}  // namespace gaitsweep::kkt
