#pragma once
/// \file
/// Learners that generalize the gait library: fit on task points K ∈ R^{n×2} and targets
/// Z ∈ R^{n×m} (cyclic coordinates z plus the distribution parameters w), predict one k or
/// a batch. Every learner is deterministic (seeded where it draws); any scaling of inputs or
/// outputs lives inside it and is documented with it.
///
/// A trained learner is a LearnerState: its kind, scalar parameters and named arrays. That is
/// what the model file stores (learn/model_file.hpp); restoreLearner() rebuilds it.

#include <cstdint>
#include <map>
#include <memory>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace gaitsweep::learn {

/// Everything a trained learner needs to predict, by name.
struct LearnerState {
  std::string kind;                              //!< knn, tree, poly, epssvr, nusvr, gpr
  std::map<std::string, double> scalars;
  std::map<std::string, Eigen::MatrixXd> arrays;

  /// The array `name`, checked to be rows × cols (−1: any); throws std::runtime_error naming
  /// the array and the shapes when it is missing or ill-shaped.
  const Eigen::MatrixXd& array(const std::string& name, Eigen::Index rows = -1, Eigen::Index cols = -1) const;
  double scalar(const std::string& name) const;  //!< throws std::runtime_error when missing
};

class Learner {
 public:
  virtual ~Learner() = default;
  /// The kind and its hyperparameters, e.g. "knn(n=5, distance)".
  virtual std::string name() const = 0;
  /// K: n × 2 task points (k_s, k_t); Z: n × m targets. Throws std::invalid_argument on
  /// mismatched sizes or too few samples.
  virtual void fit(const Eigen::MatrixXd& K, const Eigen::MatrixXd& Z) = 0;
  /// Prediction for one task point into `out` (m entries, preallocated; no allocation).
  virtual void predict(const Eigen::Vector2d& k, Eigen::Ref<Eigen::VectorXd> out) const = 0;
  /// Predictions for a batch of task points (rows).
  Eigen::MatrixXd predict(const Eigen::MatrixXd& K) const;
  virtual int outputs() const = 0;
  virtual LearnerState state() const = 0;
  /// Takes a state written by state() of the same kind; throws std::runtime_error on a
  /// missing or ill-shaped entry.
  virtual void restore(const LearnerState& s) = 0;
};

/// Mean and standard deviation of each column (population, as scikit-learn's
/// StandardScaler): standardized x = (x − mean) / std, a std of 0 is treated as 1.
struct Standardizer {
  Eigen::VectorXd mean, scale;
  void fit(const Eigen::MatrixXd& X);
};

/// A 2-D Standardizer for task points with fixed-size arithmetic (no allocation).
struct InputScaler {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  Eigen::Vector2d scale = Eigen::Vector2d::Ones();
  void fit(const Eigen::MatrixXd& K);
  Eigen::Vector2d apply(const Eigen::Vector2d& k) const { return (k - mean).cwiseQuotient(scale); }
  void store(LearnerState& s) const;
  void load(const LearnerState& s);
};

/// Throws std::invalid_argument unless K is n × 2 and Z is n × m with n ≥ min_samples.
void checkFitShapes(const char* learner, const Eigen::MatrixXd& K, const Eigen::MatrixXd& Z, int min_samples);

/// A learner and its hyperparameters, as the CLI, the grid search and the database name them.
/// Only the fields of `kind` matter.
struct LearnerSpec {
  std::string kind = "knn";  //!< knn, tree, poly, epssvr, nusvr, gpr
  // knn
  int neighbors = 5;
  std::string weights = "distance";  //!< uniform, distance
  // tree (0: unlimited)
  int max_depth = 5;
  // poly
  int degree = 5;
  double alpha = 1e-6;  //!< ridge penalty on standardized inputs and outputs
  // epssvr, nusvr
  std::string kernel = "rbf";  //!< rbf, poly
  double C = 1e3;
  double epsilon = 0.1;
  double nu = 0.5;
  double gamma = 0.5;  //!< always explicit; the paper-era default was 1 / n_features
  double coef0 = 1.0;
  int kernel_degree = 3;
  double tolerance = 1e-3;
  int threads = 0;  //!< 0: all cores
  // gpr
  std::string correlation = "absolute_exponential";  //!< squared_exponential, absolute_exponential, cubic, linear
  double nugget = 3e-2;
  double theta0 = 1.0, theta0_kt = 0.0;  //!< start (or fixed) θ for k_s and k_t; theta0_kt 0: = theta0
  double theta_lower = 1e-3, theta_upper = 1e2;
  bool optimize_theta = true;
  int restarts = 3;
  std::uint64_t seed = 1;
};

/// "knn neighbors=5 weights=distance" and the like: only the fields that matter for kind.
std::string describe(const LearnerSpec& spec);
/// Throws std::invalid_argument naming the field, the value and what is allowed.
void validate(const LearnerSpec& spec);
std::unique_ptr<Learner> makeLearner(const LearnerSpec& spec);
/// A learner rebuilt from its state (kind from s.kind); throws std::runtime_error.
std::unique_ptr<Learner> restoreLearner(const LearnerState& s);
/// The names of the registered kinds, in registry order.
const std::vector<std::string>& learnerKinds();
/// The hyperparameter grid that the evaluation searches for a kind (quick: a handful).
std::vector<LearnerSpec> hyperparameterGrid(const std::string& kind, bool quick);

/// Reports a bad field of a spec (throws): field, value, what is allowed.
using SpecFail = std::function<void(const std::string&, const std::string&, const std::string&)>;

/// One learner kind: the registry's entry (src/registry.cpp). Adding a learner is one entry.
struct LearnerKind {
  std::string name;     //!< as the CLI, the database and the model file name it
  std::string summary;  //!< one line for help texts
  void (*describe)(const LearnerSpec&, std::ostream&);   //!< its fields, after the name
  void (*validate)(const LearnerSpec&, const SpecFail&);
  std::unique_ptr<Learner> (*make)(const LearnerSpec&);
  std::unique_ptr<Learner> (*blank)();                   //!< to restore a stored state into
  std::vector<LearnerSpec> (*grid)(const LearnerSpec& base, bool quick);
};
const std::vector<LearnerKind>& learnerRegistry();
/// The entry of `name`; throws std::invalid_argument listing the kinds.
const LearnerKind& learnerKind(const std::string& name);

}  // namespace gaitsweep::learn
