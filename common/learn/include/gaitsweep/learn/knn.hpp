#pragma once
/// \file
/// n-nearest neighbours.

#include <array>

#include "gaitsweep/learn/learner.hpp"

namespace gaitsweep::learn {

enum class KnnWeights { kUniform, kDistance };

/// n-nearest neighbours (paper Sec. VI) on standardized inputs (InputScaler; the
/// scikit-learn reference uses StandardScaler + KNeighborsRegressor with the same setting).
/// Uniform weights average the n nearest targets; distance weights use 1/d, and an exact
/// hit (d = 0) returns the mean of the samples at distance 0. Ties in distance are broken by
/// training index (lower first), so results do not depend on a search tree.
class KnnLearner : public Learner {
 public:
  KnnLearner(int neighbors, KnnWeights weights);
  std::string name() const override;
  void fit(const Eigen::MatrixXd& K, const Eigen::MatrixXd& Z) override;
  void predict(const Eigen::Vector2d& k, Eigen::Ref<Eigen::VectorXd> out) const override;
  using Learner::predict;
  int outputs() const override { return static_cast<int>(Z_.cols()); }
  LearnerState state() const override;
  void restore(const LearnerState& s) override;

 private:
  int neighbors_;
  KnnWeights weights_;
  InputScaler scaler_;
  Eigen::Matrix<double, Eigen::Dynamic, 2> K_;  //!< standardized training inputs
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Z_;  //!< a sample's targets contiguous
};

}  // namespace gaitsweep::learn
