#pragma once
/// \file
/// The SVR dual solved by sequential minimal optimization on a dense kernel matrix (private to
/// the learn module).

#include <Eigen/Core>

namespace gaitsweep::learn::detail {

/// The kernel matrix of the training points and what every two-variable step needs from it,
/// built once per fit and shared by all outputs (and threads).
struct SmoKernel {
  Eigen::MatrixXd K;                //!< n × n kernel matrix
  Eigen::MatrixXd inverse_curvature;  //!< 1 / max(τ, K_ii + K_jj − 2 K_ij): a pair's step
  explicit SmoKernel(Eigen::MatrixXd kernel);
  int size() const { return static_cast<int>(K.rows()); }
};

/// One output's solution: f(x) = Σ_k coef_k K(x_k, x) − rho.
struct SmoSolution {
  Eigen::VectorXd coef;  //!< α_k − α*_k per training point
  Eigen::VectorXd alpha, alpha_star;  //!< the dual variables (a feasible start for the same problem)
  double rho = 0.0;
  long iterations = 0;
  bool converged = false;  //!< false: the iteration limit stopped it
};

/// ε-SVR: min ½ (α−α*)ᵀ K (α−α*) + ε Σ(α+α*) − zᵀ(α−α*), Σ(α−α*) = 0, 0 ≤ α, α* ≤ C.
/// `tolerance` bounds the maximal
/// violation of the KKT conditions, m(α) − M(α), as libsvm's `eps` does.
/// `start`, when given, is the solution of a problem with the same K, C and ε (another output):
/// its dual variables are feasible here, and the solver starts from them.
SmoSolution solveEpsilonSvr(const SmoKernel& K, const Eigen::VectorXd& z, double C, double epsilon,
                            double tolerance, const SmoSolution* start = nullptr);

/// ν-SVR (Schölkopf et al.), in libsvm's scaling: min ½ (α−α*)ᵀ K (α−α*) − zᵀ(α−α*),
/// Σ(α−α*) = 0, Σ(α+α*) = C ν n, 0 ≤ α, α* ≤ C.
SmoSolution solveNuSvr(const SmoKernel& K, const Eigen::VectorXd& z, double C, double nu, double tolerance,
                       const SmoSolution* start = nullptr);

}  // namespace gaitsweep::learn::detail
