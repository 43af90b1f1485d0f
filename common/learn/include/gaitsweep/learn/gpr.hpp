#pragma once
/// \file
/// Gaussian process regression as universal kriging (scikit-learn's former GaussianProcess).

#include <array>
#include <cstdint>
#include <vector>

#include "gaitsweep/learn/learner.hpp"

namespace gaitsweep::learn {

/// Correlation models r(θ, d) of the componentwise distance d = |x − x'| (standardized k),
/// as scikit-learn's GaussianProcess (≤ 0.19) defined them:
/// squared exponential exp(−Σ θ_i d_i²); absolute exponential exp(−Σ θ_i d_i) (an L1 product,
/// not Matérn-½ of the Euclidean distance); cubic Π (1 − 3 ξ_i² + 2 ξ_i³) with
/// ξ_i = min(1, θ_i d_i); linear Π max(0, 1 − θ_i d_i).
enum class Correlation { kSquaredExponential, kAbsoluteExponential, kCubic, kLinear };
Correlation correlationFromName(const std::string& name);  //!< throws std::invalid_argument
const char* correlationName(Correlation c);
double correlate(Correlation c, const Eigen::Vector2d& theta, const Eigen::Vector2d& d);

struct GprOptions {
  Correlation correlation = Correlation::kAbsoluteExponential;
  double nugget = 3e-2;  //!< added to R's diagonal: relative to the profiled process variance
  Eigen::Vector2d theta0 = Eigen::Vector2d::Ones();  //!< start (or the fixed value without optimize)
  double theta_lower = 1e-3, theta_upper = 1e2;      //!< bounds of each θ_i for the likelihood search
  bool optimize = true;
  int restarts = 3;  //!< random log-uniform restarts after theta0
  std::uint64_t seed = 1;
};

/// The options of a `gpr` learner spec (the registry's conversion, also for fixing θ).
GprOptions gprOptions(const LearnerSpec& spec);

/// Gaussian process regression (paper Sec. VI): universal kriging with a constant trend, the
/// algorithm of scikit-learn's old GaussianProcess. X and every output standardized (population
/// std); R = r(θ, |x_i − x_j|) + nugget·I; the constant trend β by generalized least squares
/// (through the Cholesky factor and a QR of C⁻¹F); the process variance σ² profiled out per
/// output; one anisotropic θ shared by all outputs, chosen by maximizing the reduced likelihood
/// −(Σ_j σ_j²) det(R)^{1/n} over log θ (Nelder–Mead from theta0 and seeded log-uniform restarts,
/// inside the bounds). Mean: ŷ(x) = β + r(x)ᵀ γ with γ = R⁻¹(y − Fβ); variance:
/// σ² (1 − rᵀR⁻¹r + u²), u = (Fᵀ R⁻¹ r − 1) / (Fᵀ R⁻¹ F)^{1/2}.
class GprLearner : public Learner {
 public:
  explicit GprLearner(const GprOptions& options);
  std::string name() const override;
  void fit(const Eigen::MatrixXd& K, const Eigen::MatrixXd& Z) override;
  void predict(const Eigen::Vector2d& k, Eigen::Ref<Eigen::VectorXd> out) const override;
  using Learner::predict;
  /// The predictive variance of every output at k (in output units²; allocates).
  Eigen::VectorXd variance(const Eigen::Vector2d& k) const;
  int outputs() const override { return static_cast<int>(A_.cols()); }
  LearnerState state() const override;
  void restore(const LearnerState& s) override;
  const Eigen::Vector2d& theta() const { return theta_; }
  /// The reduced likelihood at θ for standardized data (−inf where R is not positive definite).
  static double reducedLikelihood(Correlation c, double nugget, const Eigen::Vector2d& theta,
                                  const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y);
  double likelihood() const { return likelihood_; }

 private:
  static constexpr std::size_t kMaxLevels = 512;
  void indexLevels();

  GprOptions o_;
  Eigen::Vector2d theta_ = Eigen::Vector2d::Ones();
  double likelihood_ = 0.0;
  InputScaler scaler_;
  Eigen::Matrix<double, Eigen::Dynamic, 2> X_;  //!< standardized training inputs
  Eigen::MatrixXd A_;                           //!< n × m: γ scaled to output units
  Eigen::VectorXd offset_;                      //!< m: output mean + std · β
  // For the variance.
  Eigen::MatrixXd L_;        //!< Cholesky factor of R (lower)
  Eigen::VectorXd Ft_;       //!< C⁻¹ F
  double G_ = 1.0;           //!< ‖C⁻¹ F‖ (the QR's R factor, 1 × 1)
  Eigen::VectorXd sigma2_;   //!< process variance per output, in output units²
  // The distinct training values per input dimension and each sample's index among them
  // (predict() evaluates the correlation's factor once per value when there are few).
  std::array<std::vector<double>, 2> levels_;
  std::array<std::vector<int>, 2> level_of_;
  bool separable_ = false;
};

}  // namespace gaitsweep::learn
