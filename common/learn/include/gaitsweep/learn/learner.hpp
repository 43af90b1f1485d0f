#pragma once
/// \file
/// Learners that generalize the gait library: fit on task points K ∈ R^{n×2} and targets
/// Z ∈ R^{n×m} (cyclic coordinates z plus the distribution parameters w), predict one k or
/// a batch. Every learner is deterministic; any scaling of inputs or outputs lives inside it
/// and is documented with it.

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace gaitsweep::learn {

class Learner {
 public:
  virtual ~Learner() = default;
  virtual std::string name() const = 0;
  /// K: n × 2 task points (k_s, k_t); Z: n × m targets. Throws std::invalid_argument on
  /// mismatched sizes or too few samples.
  virtual void fit(const Eigen::MatrixXd& K, const Eigen::MatrixXd& Z) = 0;
  /// Prediction for one task point into `out` (m entries, preallocated; no allocation).
  virtual void predict(const Eigen::Vector2d& k, Eigen::Ref<Eigen::VectorXd> out) const = 0;
  /// Predictions for a batch of task points (rows).
  Eigen::MatrixXd predict(const Eigen::MatrixXd& K) const;
  virtual int outputs() const = 0;
};

/// Mean and standard deviation of each input column (population, as scikit-learn's
/// StandardScaler): standardized k = (k − mean) / std (std 0 is treated as 1).
struct InputScaler {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  Eigen::Vector2d scale = Eigen::Vector2d::Ones();
  void fit(const Eigen::MatrixXd& K);
  Eigen::Vector2d apply(const Eigen::Vector2d& k) const {
    return (k - mean).cwiseQuotient(scale);
  }
};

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

 private:
  int neighbors_;
  KnnWeights weights_;
  InputScaler scaler_;
  Eigen::Matrix<double, Eigen::Dynamic, 2> K_;  //!< standardized training inputs
  Eigen::MatrixXd Z_;
};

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
  Eigen::MatrixXd values_;  //!< leaf means
  std::vector<Eigen::VectorXd> leaf_values_;
};

}  // namespace gaitsweep::learn
