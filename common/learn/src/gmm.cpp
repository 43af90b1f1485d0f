#include "gaitsweep/learn/gmm.hpp"

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>

namespace gaitsweep::learn {

namespace {

constexpr double kLog2Pi = 1.8378770664093453;

double logSumExp(const Eigen::RowVectorXd& v) {
  const double m = v.maxCoeff();
  if (!std::isfinite(m)) return m;
  return m + std::log((v.array() - m).exp().sum());
}

/// Seeded k-means++ centres followed by Lloyd iterations; returns hard labels.
std::vector<int> kmeans(const Eigen::MatrixXd& X, int k, std::mt19937_64& rng) {
  const Eigen::Index n = X.rows();
  Eigen::MatrixXd centres(k, X.cols());
  std::uniform_int_distribution<Eigen::Index> pick(0, n - 1);
  centres.row(0) = X.row(pick(rng));
  Eigen::VectorXd d2 = (X.rowwise() - centres.row(0)).rowwise().squaredNorm();
  for (int c = 1; c < k; ++c) {
    const double total = d2.sum();
    Eigen::Index chosen = pick(rng);
    if (total > 0.0) {
      std::uniform_real_distribution<double> u(0.0, total);
      double target = u(rng);
      for (chosen = 0; chosen < n - 1 && (target -= d2[chosen]) > 0.0; ++chosen) {
      }
    }
    centres.row(c) = X.row(chosen);
    d2 = d2.cwiseMin((X.rowwise() - centres.row(c)).rowwise().squaredNorm());
  }
  std::vector<int> label(n, 0);
  for (int iter = 0; iter < 100; ++iter) {
    bool changed = false;
    for (Eigen::Index i = 0; i < n; ++i) {
      Eigen::Index best = 0;
      (centres.rowwise() - X.row(i)).rowwise().squaredNorm().minCoeff(&best);
      if (label[i] != best) changed = true, label[i] = static_cast<int>(best);
    }
    if (!changed && iter > 0) break;
    Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(k, X.cols());
    Eigen::VectorXd count = Eigen::VectorXd::Zero(k);
    for (Eigen::Index i = 0; i < n; ++i) sum.row(label[i]) += X.row(i), count[label[i]] += 1.0;
    for (int c = 0; c < k; ++c)
      if (count[c] > 0) centres.row(c) = sum.row(c) / count[c];
  }
  return label;
}

}  // namespace

void GaussianMixture::mStep(const Eigen::MatrixXd& X, const Eigen::MatrixXd& resp, double reg_covar) {
  const Eigen::Index n = X.rows(), k = resp.cols();
  const Eigen::VectorXd nk = resp.colwise().sum().transpose().array() + 10 * std::numeric_limits<double>::epsilon();
  weights_ = nk / static_cast<double>(n);
  means_ = (resp.transpose() * X).array().colwise() / nk.array();
  covariances_.assign(k, Eigen::MatrixXd());
  chol_.assign(k, Eigen::MatrixXd());
  for (Eigen::Index c = 0; c < k; ++c) {
    const Eigen::MatrixXd diff = X.rowwise() - means_.row(c);
    Eigen::MatrixXd cov = (diff.transpose() * resp.col(c).asDiagonal() * diff) / nk[c];
    cov.diagonal().array() += reg_covar;
    Eigen::LLT<Eigen::MatrixXd> llt(cov);
    if (llt.info() != Eigen::Success)
      throw std::runtime_error("gmm: a covariance is not positive definite; raise reg_covar");
    covariances_[c] = cov;
    chol_[c] = llt.matrixL();
  }
}

Eigen::MatrixXd GaussianMixture::weightedLogDensity(const Eigen::MatrixXd& X) const {
  const Eigen::Index d = X.cols(), k = weights_.size();
  Eigen::MatrixXd out(X.rows(), k);
  for (Eigen::Index c = 0; c < k; ++c) {
    const double logdet = 2.0 * chol_[c].diagonal().array().log().sum();
    const Eigen::MatrixXd diff = (X.rowwise() - means_.row(c)).transpose();
    const Eigen::MatrixXd y = chol_[c].triangularView<Eigen::Lower>().solve(diff);
    out.col(c) = (-0.5 * (static_cast<double>(d) * kLog2Pi + logdet) - 0.5 * y.colwise().squaredNorm().array() +
                  std::log(weights_[c]))
                     .transpose();
  }
  return out;
}

void GaussianMixture::fit(const Eigen::MatrixXd& X, const GmmOptions& o) {
  if (o.components < 1 || X.rows() < o.components)
    throw std::invalid_argument("gmm: components = " + std::to_string(o.components) + " for " +
                                std::to_string(X.rows()) + " samples (allowed: 1 to the sample count)");
  if (!X.allFinite()) throw std::invalid_argument("gmm: the samples hold a non-finite value");
  if (o.inits < 1 || o.max_iterations < 1) throw std::invalid_argument("gmm: inits and max_iterations must be >= 1");
  std::mt19937_64 rng(o.seed);
  double best = -std::numeric_limits<double>::infinity();
  GaussianMixture best_model;
  for (int init = 0; init < o.inits; ++init) {
    const std::vector<int> label = kmeans(X, o.components, rng);
    Eigen::MatrixXd resp = Eigen::MatrixXd::Zero(X.rows(), o.components);
    for (Eigen::Index i = 0; i < X.rows(); ++i) resp(i, label[i]) = 1.0;
    GaussianMixture g;
    g.mStep(X, resp, o.reg_covar);
    double previous = -std::numeric_limits<double>::infinity(), mean_ll = previous;
    for (g.iterations_ = 1; g.iterations_ <= o.max_iterations; ++g.iterations_) {
      const Eigen::MatrixXd lp = g.weightedLogDensity(X);
      double total = 0.0;
      for (Eigen::Index i = 0; i < X.rows(); ++i) {
        const double norm = logSumExp(lp.row(i));
        total += norm;
        resp.row(i) = (lp.row(i).array() - norm).exp();
      }
      mean_ll = total / static_cast<double>(X.rows());
      if (std::abs(mean_ll - previous) < o.tolerance) {
        g.converged_ = true;
        break;
      }
      previous = mean_ll;
      g.mStep(X, resp, o.reg_covar);
    }
    g.iterations_ = std::min(g.iterations_, o.max_iterations);
    if (mean_ll > best) best = mean_ll, best_model = std::move(g);
  }
  *this = std::move(best_model);
}

double GaussianMixture::logLikelihood(const Eigen::MatrixXd& X) const {
  const Eigen::MatrixXd lp = weightedLogDensity(X);
  double total = 0.0;
  for (Eigen::Index i = 0; i < X.rows(); ++i) total += logSumExp(lp.row(i));
  return total;
}

double GaussianMixture::bic(const Eigen::MatrixXd& X) const {
  const double d = static_cast<double>(X.cols()), k = components();
  const double params = k * d + k * d * (d + 1) / 2.0 + (k - 1);
  return -2.0 * logLikelihood(X) + params * std::log(static_cast<double>(X.rows()));
}

Eigen::MatrixXd GaussianMixture::responsibilities(const Eigen::MatrixXd& X) const {
  Eigen::MatrixXd lp = weightedLogDensity(X);
  for (Eigen::Index i = 0; i < X.rows(); ++i) {
    const double norm = logSumExp(lp.row(i));
    lp.row(i) = (lp.row(i).array() - norm).exp();
  }
  return lp;
}

std::vector<int> GaussianMixture::labels(const Eigen::MatrixXd& X) const {
  const Eigen::MatrixXd lp = weightedLogDensity(X);
  std::vector<int> out(X.rows());
  for (Eigen::Index i = 0; i < X.rows(); ++i) {
    Eigen::Index c = 0;
    lp.row(i).maxCoeff(&c);
    out[i] = static_cast<int>(c);
  }
  return out;
}

GaussianMixture fitBestGmm(const Eigen::MatrixXd& X, int max_components, const GmmOptions& base) {
  GaussianMixture best;
  double best_bic = std::numeric_limits<double>::infinity();
  for (int k = 1; k <= std::min<int>(max_components, static_cast<int>(X.rows())); ++k) {
    GmmOptions o = base;
    o.components = k;
    GaussianMixture g;
    g.fit(X, o);
    const double b = g.bic(X);
    if (b < best_bic) best_bic = b, best = std::move(g);
  }
  return best;
}

}  // namespace gaitsweep::learn
