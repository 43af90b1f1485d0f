#pragma once
/// \file
/// ε- and ν-support vector regression, one model per output (our SMO, libsvm's formulation).

#include "gaitsweep/learn/learner.hpp"

namespace gaitsweep::learn {

enum class SvrType { kEpsilon, kNu };
enum class SvrKernel { kRbf, kPoly };

struct SvrOptions {
  SvrType type = SvrType::kNu;
  SvrKernel kernel = SvrKernel::kRbf;
  double C = 1e3;
  double epsilon = 0.1;  //!< ε-SVR tube (on standardized outputs)
  double nu = 0.5;       //!< ν-SVR
  double gamma = 0.5;    //!< always explicit (the paper-era default was 1 / n_features = 0.5)
  double coef0 = 1.0;    //!< poly kernel (γ x·y + coef0)^degree
  int degree = 3;
  double tolerance = 1e-3;  //!< stopping tolerance on the KKT violation (libsvm's eps, scikit-learn's tol)
  int threads = 0;          //!< training threads over outputs; 0: all cores
};

/// Support vector regression (paper Sec. VI), one model per output, on standardized k and
/// standardized outputs (each output (z − mean) / std, so that one ε or ν suits all; the
/// scikit-learn reference applies StandardScaler to X and to each y alike). Each output's dual
/// is solved by our SMO (libsvm's formulation and stopping rule, second-order working sets,
/// shrinking) on one kernel matrix shared by every output; the outputs run in fixed chains of
/// neighbours, each warm-started from the previous one's dual, the chains in parallel (the
/// model does not depend on the thread count). Prediction: every model's support vectors are
/// training points, so one kernel row k(x, x_i) over the union of support vectors serves all
/// outputs, and out = offset + Aᵀ k with the dual coefficients (already scaled back to the
/// outputs' units) in A.
class SvrLearner : public Learner {
 public:
  explicit SvrLearner(const SvrOptions& options);
  std::string name() const override;
  void fit(const Eigen::MatrixXd& K, const Eigen::MatrixXd& Z) override;
  void predict(const Eigen::Vector2d& k, Eigen::Ref<Eigen::VectorXd> out) const override;
  using Learner::predict;
  int outputs() const override { return static_cast<int>(A_.cols()); }
  LearnerState state() const override;
  void restore(const LearnerState& s) override;
  int supportVectors() const { return static_cast<int>(S_.rows()); }

 private:
  double kernel(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const;
  SvrOptions o_;
  InputScaler scaler_;
  Eigen::Matrix<double, Eigen::Dynamic, 2> S_;  //!< standardized support vectors (union over outputs)
  Eigen::MatrixXd A_;                           //!< |S| × m dual coefficients, in output units
  Eigen::VectorXd offset_;                      //!< m
};

}  // namespace gaitsweep::learn
