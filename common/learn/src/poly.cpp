#include "gaitsweep/learn/poly.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <Eigen/SVD>

namespace gaitsweep::learn {

PolyLearner::PolyLearner(int degree, double alpha) : degree_(degree), alpha_(alpha) {
  if (degree < 1 || degree > kMaxDegree)
    throw std::invalid_argument("poly degree " + std::to_string(degree) + " must be in [1, " +
                                std::to_string(kMaxDegree) + "]");
  if (!(alpha >= 0.0) || !std::isfinite(alpha)) throw std::invalid_argument("poly alpha must be >= 0");
}

std::string PolyLearner::name() const {
  std::ostringstream o;
  o << "poly(degree=" << degree_ << ", alpha=" << alpha_ << ")";
  return o.str();
}

void PolyLearner::monomials(const Eigen::Vector2d& x, double* phi) const {
  // scikit-learn's order: by total degree, then decreasing power of the first input.
  std::array<double, kMaxDegree + 1> p0, p1;
  p0[0] = p1[0] = 1.0;
  for (int d = 1; d <= degree_; ++d) {
    p0[d] = p0[d - 1] * x[0];
    p1[d] = p1[d - 1] * x[1];
  }
  int f = 0;
  for (int d = 1; d <= degree_; ++d)
    for (int a = d; a >= 0; --a) phi[f++] = p0[a] * p1[d - a];
}

void PolyLearner::fit(const Eigen::MatrixXd& K, const Eigen::MatrixXd& Z) {
  checkFitShapes("poly", K, Z, 2);
  scaler_.fit(K);
  const int F = features(degree_);
  const Eigen::Index n = K.rows();
  Eigen::MatrixXd Phi(n, F);
  std::array<double, 64> phi{};
  for (Eigen::Index i = 0; i < n; ++i) {
    monomials(scaler_.apply(Eigen::Vector2d(K(i, 0), K(i, 1))), phi.data());
    for (int f = 0; f < F; ++f) Phi(i, f) = phi[f];
  }
  const Eigen::RowVectorXd phi_mean = Phi.colwise().mean();
  const Eigen::RowVectorXd z_mean = Z.colwise().mean();
  Phi.rowwise() -= phi_mean;
  const Eigen::MatrixXd Zc = Z.rowwise() - z_mean;
  const Eigen::BDCSVD<Eigen::MatrixXd> svd(Phi, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd& s = svd.singularValues();
  const double floor = s.size() ? s[0] * std::numeric_limits<double>::epsilon() * std::max<Eigen::Index>(n, F) : 0.0;
  Eigen::VectorXd d(s.size());
  for (Eigen::Index i = 0; i < s.size(); ++i)
    d[i] = alpha_ > 0.0 ? s[i] / (s[i] * s[i] + alpha_) : (s[i] > floor ? 1.0 / s[i] : 0.0);
  W_ = svd.matrixV() * d.asDiagonal() * (svd.matrixU().transpose() * Zc);
  intercept_ = (z_mean - phi_mean * W_).transpose();
}

void PolyLearner::predict(const Eigen::Vector2d& k, Eigen::Ref<Eigen::VectorXd> out) const {
  std::array<double, 64> phi;
  monomials(scaler_.apply(k), phi.data());
  out = intercept_;
  out.noalias() += W_.transpose() * Eigen::Map<const Eigen::VectorXd>(phi.data(), W_.rows());
}

LearnerState PolyLearner::state() const {
  LearnerState s;
  s.kind = "poly";
  s.scalars["degree"] = degree_;
  s.scalars["alpha"] = alpha_;
  scaler_.store(s);
  s.arrays["W"] = W_;
  s.arrays["intercept"] = intercept_;
  return s;
}

void PolyLearner::restore(const LearnerState& s) {
  const double degree = s.scalar("degree");
  if (!(degree >= 1 && degree <= kMaxDegree)) throw std::runtime_error("poly: degree out of range");
  degree_ = static_cast<int>(degree);
  alpha_ = s.scalar("alpha");
  scaler_.load(s);
  W_ = s.array("W", features(degree_), -1);
  intercept_ = s.array("intercept", W_.cols(), 1);
}

}  // namespace gaitsweep::learn
