#pragma once
/// \file
/// Polynomial ridge regression.

#include "gaitsweep/learn/learner.hpp"

namespace gaitsweep::learn {

/// Polynomial regression of a fixed total degree (paper Sec. VI) with an L2 penalty: on
/// standardized k (InputScaler), all monomials k_s^a k_t^b with 1 ≤ a + b ≤ degree (in
/// scikit-learn's PolynomialFeatures order), an unpenalized intercept, and
/// min ‖Z − 1 b − Φ W‖² + α ‖W‖². The normal equations are badly conditioned at high degree,
/// so the solve goes through the SVD of the centred features (as scikit-learn's Ridge with
/// solver = "svd"): W = V diag(s / (s² + α)) Uᵀ Z_c; with α = 0 singular values below the
/// rounding floor are dropped (minimum-norm least squares).
class PolyLearner : public Learner {
 public:
  static constexpr int kMaxDegree = 9;
  PolyLearner(int degree, double alpha);
  std::string name() const override;
  void fit(const Eigen::MatrixXd& K, const Eigen::MatrixXd& Z) override;
  void predict(const Eigen::Vector2d& k, Eigen::Ref<Eigen::VectorXd> out) const override;
  using Learner::predict;
  int outputs() const override { return static_cast<int>(W_.cols()); }
  LearnerState state() const override;
  void restore(const LearnerState& s) override;
  static int features(int degree) { return (degree + 1) * (degree + 2) / 2 - 1; }

 private:
  /// Monomials of standardized x into phi (features(degree_) entries).
  void monomials(const Eigen::Vector2d& x, double* phi) const;
  int degree_;
  double alpha_;
  InputScaler scaler_;
  Eigen::MatrixXd W_;          //!< features × m
  Eigen::VectorXd intercept_;  //!< m
};

}  // namespace gaitsweep::learn
