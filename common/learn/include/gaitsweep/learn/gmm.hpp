#pragma once
/// \file
/// Gaussian mixture models (EM, full covariance) with the component count chosen by BIC.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace gaitsweep::learn {

struct GmmOptions {
  int components = 2;
  int max_iterations = 200;
  double tolerance = 1e-6;     //!< on the change of the mean log-likelihood per sample
  double reg_covar = 1e-6;     //!< added to every covariance diagonal (as scikit-learn)
  int inits = 3;               //!< k-means++ initializations; the best log-likelihood wins
  std::uint64_t seed = 1;
};

/// A Gaussian mixture fitted by expectation–maximization with full covariances, started from
/// seeded k-means++ centres (a few Lloyd iterations, then hard assignments as responsibilities,
/// as scikit-learn's init_params = "k-means").
class GaussianMixture {
 public:
  /// X: n × d samples. Throws std::invalid_argument for n < components or bad options.
  void fit(const Eigen::MatrixXd& X, const GmmOptions& options);
  /// Per-sample log-likelihood, summed.
  double logLikelihood(const Eigen::MatrixXd& X) const;
  /// Bayesian information criterion: −2 log L + p log n (p: free parameters).
  double bic(const Eigen::MatrixXd& X) const;
  std::vector<int> labels(const Eigen::MatrixXd& X) const;
  Eigen::MatrixXd responsibilities(const Eigen::MatrixXd& X) const;
  int components() const { return static_cast<int>(weights_.size()); }
  const Eigen::VectorXd& weights() const { return weights_; }
  const Eigen::MatrixXd& means() const { return means_; }  //!< components × d
  const std::vector<Eigen::MatrixXd>& covariances() const { return covariances_; }
  int iterations() const { return iterations_; }
  bool converged() const { return converged_; }

 private:
  /// log N(x | μ_c, Σ_c) + log w_c for every sample and component (n × components).
  Eigen::MatrixXd weightedLogDensity(const Eigen::MatrixXd& X) const;
  void mStep(const Eigen::MatrixXd& X, const Eigen::MatrixXd& resp, double reg_covar);
  Eigen::VectorXd weights_;
  Eigen::MatrixXd means_;
  std::vector<Eigen::MatrixXd> covariances_;
  std::vector<Eigen::MatrixXd> chol_;  //!< lower Cholesky factors of the covariances
  int iterations_ = 0;
  bool converged_ = false;
};

/// Fits 1..max_components mixtures and returns the one of lowest BIC.
GaussianMixture fitBestGmm(const Eigen::MatrixXd& X, int max_components, const GmmOptions& base);

}  // namespace gaitsweep::learn
