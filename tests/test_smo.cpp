// The SVR dual solver (common/learn/src/smo.*): its solutions satisfy the dual's constraints
// and KKT conditions, checked here from scratch; a warm start from another output's solution
// reaches the same optimum; and it agrees with libsvm 3.24 on the same problem.

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <libsvm/svm.h>

#include "smo.hpp"

namespace gaitsweep::learn::detail {
namespace {

constexpr double kGamma = 0.5;

struct Problem {
  std::vector<Eigen::Vector2d> x;
  Eigen::MatrixXd K;
  Eigen::VectorXd z, z2;  // two outputs (z2 a neighbour of z, as neighbouring spline coefficients are)
};

Problem problem(int n) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  Problem p;
  p.x.resize(n);
  p.K.resize(n, n);
  p.z.resize(n);
  p.z2.resize(n);
  for (int i = 0; i < n; ++i) {
    p.x[i] = {u(rng), u(rng)};
    p.z[i] = std::sin(1.3 * p.x[i][0]) * std::cos(0.7 * p.x[i][1]) + 0.05 * u(rng);
    p.z2[i] = 1.05 * p.z[i] + 0.1 * p.x[i][1];
  }
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) p.K(i, j) = std::exp(-kGamma * (p.x[i] - p.x[j]).squaredNorm());
  return p;
}

/// The dual's feasibility and KKT conditions, recomputed from (α, α*) alone: with
/// w = z − K(α − α*), v(α_k) = w_k − s and v(α*_k) = w_k + s, the largest v over I_up and the
/// least over I_low differ by less than the tolerance (per sign for ν-SVR).
void expectOptimal(const SmoSolution& s, const Problem& p, const Eigen::VectorXd& z, double C, double shift,
                   bool nu, double nu_value, double tolerance) {
  const int n = static_cast<int>(z.size());
  ASSERT_TRUE(s.converged);
  for (int k = 0; k < n; ++k) {
    EXPECT_GE(s.alpha[k], 0.0);
    EXPECT_LE(s.alpha[k], C);
    EXPECT_GE(s.alpha_star[k], 0.0);
    EXPECT_LE(s.alpha_star[k], C);
  }
  EXPECT_NEAR((s.alpha - s.alpha_star).sum(), 0.0, 1e-9 * C * n);
  if (nu) {
    EXPECT_NEAR((s.alpha + s.alpha_star).sum(), C * nu_value * n, 1e-9 * C * n);
  }
  const Eigen::VectorXd w = z - p.K * (s.alpha - s.alpha_star);
  double up[2] = {-1e300, -1e300}, low[2] = {1e300, 1e300};
  for (int k = 0; k < n; ++k) {
    if (s.alpha[k] < C) up[0] = std::max(up[0], w[k] - shift);
    if (s.alpha[k] > 0) low[0] = std::min(low[0], w[k] - shift);
    if (s.alpha_star[k] > 0) up[1] = std::max(up[1], w[k] + shift);
    if (s.alpha_star[k] < C) low[1] = std::min(low[1], w[k] + shift);
  }
  if (nu) {
    EXPECT_LT(up[0] - low[0], tolerance);
    EXPECT_LT(up[1] - low[1], tolerance);
  } else {
    EXPECT_LT(std::max(up[0], up[1]) - std::min(low[0], low[1]), tolerance);
  }
  // ε-SVR: a free α_k sits on the tube's upper edge, z_k − f(x_k) = ε (within the tolerance).
  if (nu) return;
  for (int k = 0; k < n; ++k) {
    if (s.alpha[k] > 0.0 && s.alpha[k] < C) {
      EXPECT_NEAR(w[k] + s.rho, shift, tolerance) << "point " << k;
    }
  }
}

TEST(Smo, EpsilonSvrSolutionIsOptimal) {
  const Problem p = problem(80);
  const SmoKernel K(p.K);
  const SmoSolution s = solveEpsilonSvr(K, p.z, 10.0, 0.05, 1e-6);
  EXPECT_GT(s.iterations, 10);
  expectOptimal(s, p, p.z, 10.0, 0.05, false, 0.0, 1e-6);
}

TEST(Smo, NuSvrSolutionIsOptimal) {
  const Problem p = problem(80);
  const SmoKernel K(p.K);
  const SmoSolution s = solveNuSvr(K, p.z, 5.0, 0.4, 1e-6);
  expectOptimal(s, p, p.z, 5.0, 0.0, true, 0.4, 1e-6);
}

TEST(Smo, AWarmStartReachesTheSameOptimum) {
  const Problem p = problem(80);
  const SmoKernel K(p.K);
  for (const bool nu : {false, true}) {
    const SmoSolution first = nu ? solveNuSvr(K, p.z, 5.0, 0.4, 1e-8) : solveEpsilonSvr(K, p.z, 10.0, 0.05, 1e-8);
    const SmoSolution cold = nu ? solveNuSvr(K, p.z2, 5.0, 0.4, 1e-8) : solveEpsilonSvr(K, p.z2, 10.0, 0.05, 1e-8);
    const SmoSolution warm =
        nu ? solveNuSvr(K, p.z2, 5.0, 0.4, 1e-8, &first) : solveEpsilonSvr(K, p.z2, 10.0, 0.05, 1e-8, &first);
    expectOptimal(warm, p, p.z2, nu ? 5.0 : 10.0, nu ? 0.0 : 0.05, nu, 0.4, 1e-8);
    const Eigen::VectorXd f_cold = p.K * cold.coef - Eigen::VectorXd::Constant(80, cold.rho);
    const Eigen::VectorXd f_warm = p.K * warm.coef - Eigen::VectorXd::Constant(80, warm.rho);
    EXPECT_LT((f_cold - f_warm).cwiseAbs().maxCoeff(), 1e-6) << (nu ? "nu" : "epsilon");
  }
}

void quiet(const char*) {}

/// libsvm's decision values at the training points for the same problem.
Eigen::VectorXd libsvm(const Problem& p, const Eigen::VectorXd& z, bool nu, double C, double v, double tolerance) {
  const int n = static_cast<int>(z.size());
  std::vector<svm_node> nodes(3 * n);
  std::vector<svm_node*> rows(n);
  for (int i = 0; i < n; ++i) {
    nodes[3 * i] = {1, p.x[i][0]};
    nodes[3 * i + 1] = {2, p.x[i][1]};
    nodes[3 * i + 2] = {-1, 0.0};
    rows[i] = &nodes[3 * i];
  }
  std::vector<double> y(z.data(), z.data() + n);
  svm_problem prob{n, y.data(), rows.data()};
  svm_parameter par{};
  par.svm_type = nu ? NU_SVR : EPSILON_SVR;
  par.kernel_type = RBF;
  par.gamma = kGamma;
  par.cache_size = 10;
  par.eps = tolerance;
  par.C = C;
  par.nu = v;
  par.p = v;
  par.shrinking = 1;
  svm_set_print_string_function(&quiet);
  svm_model* model = svm_train(&prob, &par);
  Eigen::VectorXd f(n);
  for (int i = 0; i < n; ++i) f[i] = svm_predict(model, rows[i]);
  svm_free_and_destroy_model(&model);
  return f;
}

TEST(Smo, AgreesWithLibsvm) {
  const Problem p = problem(60);
  const SmoKernel K(p.K);
  for (const bool nu : {false, true}) {
    const double C = nu ? 5.0 : 10.0, v = nu ? 0.4 : 0.05;
    const SmoSolution s = nu ? solveNuSvr(K, p.z, C, v, 1e-7) : solveEpsilonSvr(K, p.z, C, v, 1e-7);
    const Eigen::VectorXd ours = p.K * s.coef - Eigen::VectorXd::Constant(60, s.rho);
    // libsvm keeps its kernel cache in single precision: agreement to about 1e-5.
    EXPECT_LT((ours - libsvm(p, p.z, nu, C, v, 1e-7)).cwiseAbs().maxCoeff(), 2e-5) << (nu ? "nu" : "epsilon");
  }
}

TEST(Smo, RefusesBadInput) {
  const Problem p = problem(10);
  const SmoKernel K(p.K);
  EXPECT_THROW(solveEpsilonSvr(K, p.z.head(5), 1.0, 0.1, 1e-3), std::invalid_argument);
  EXPECT_THROW(solveEpsilonSvr(K, p.z, 0.0, 0.1, 1e-3), std::invalid_argument);
  EXPECT_THROW(solveEpsilonSvr(K, p.z, 1.0, -0.1, 1e-3), std::invalid_argument);
  EXPECT_THROW(solveNuSvr(K, p.z, 1.0, 1.5, 1e-3), std::invalid_argument);
  EXPECT_THROW(SmoKernel(Eigen::MatrixXd::Zero(3, 4)), std::invalid_argument);
}

}  // namespace
}  // namespace gaitsweep::learn::detail
