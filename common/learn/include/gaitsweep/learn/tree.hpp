#pragma once
/// \file
/// Regression tree (CART).

#include "gaitsweep/learn/learner.hpp"

namespace gaitsweep::learn {

/// Regression tree (CART, paper Sec. VI) on raw k: multi-output squared-error criterion
/// (the sum over outputs of each child's squared deviations), thresholds at the midpoint
/// between consecutive distinct values as scikit-learn places them, min leaf 1, min split 2,
/// a fixed max depth or unlimited (max_depth = 0). Among equal splits the first found wins
/// (feature 0 before 1, lower threshold first).
class TreeLearner : public Learner {
 public:
  explicit TreeLearner(int max_depth);
  std::string name() const override;
  void fit(const Eigen::MatrixXd& K, const Eigen::MatrixXd& Z) override;
  void predict(const Eigen::Vector2d& k, Eigen::Ref<Eigen::VectorXd> out) const override;
  using Learner::predict;
  int outputs() const override { return static_cast<int>(values_.cols()); }
  LearnerState state() const override;
  void restore(const LearnerState& s) override;
  int depth() const { return depth_; }
  int leaves() const;

 private:
  struct Node {
    int feature = -1;        //!< -1 for a leaf
    double threshold = 0.0;  //!< go left when k[feature] <= threshold
    int left = -1, right = -1;
    int value = -1;          //!< row of values_ for a leaf
  };
  int build(std::vector<int>& idx, int begin, int end, int depth, const Eigen::MatrixXd& K,
            const Eigen::MatrixXd& Z);
  int max_depth_;
  int depth_ = 0;
  std::vector<Node> nodes_;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> values_;  //!< leaf means, contiguous
  std::vector<Eigen::VectorXd> leaf_values_;
};

}  // namespace gaitsweep::learn
