#pragma once
/// \file
/// The exported model file and the Predictor a step planner links: load once, then predict
/// z, w and p for any task point with no allocation.
///
/// On disk a model is a Protobuf ModelEnvelope (proto/model.proto): a magic number, the format
/// version, the serialized ModelBody and an FNV-1a 64 checksum of it. The body holds the
/// learner's state, the spline layout, the robot and problem hashes, the trained task range and
/// the URDF and config texts. Loading checks all of it and fails with a ModelFileError that
/// says what is wrong.

#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "gaitsweep/learn/learner.hpp"
#include "gaitsweep/spline/bspline.hpp"

namespace gaitsweep::learn {

constexpr unsigned kModelFormatVersion = 1;

struct ModelFileError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct SplineLayout {
  int joints = 6, degree = 5, control_points = 32, cyclic_orders = 3;
  int z_dim = 0, w_dim = 0, p_dim = 0;
  std::vector<int> leg_swap;
};

/// The collocation a training sample was solved on: its task point and the normalized times
/// adaptive collocation added (empty: the problem's own knots were enough), and the
/// inequality constraints its solution holds at a bound in the problem with those times
/// (gait::activeConstraints: +(c + 1) at the upper bound, −(c + 1) at the lower; empty in
/// files written before they were recorded). A polish near it starts from both.
struct SampleCollocation {
  double ks = 0.0, kt = 0.0;
  std::vector<double> times;
  std::vector<int> active;
};

/// The phases and the double-support split of the trained gaits, and gravity: what a walk
/// planner needs besides the spline layout. single_support_ratio is 0 in files written before
/// it was recorded.
struct StepLayout {
  double single_support_ratio = 0.0;
  bool least_squares = false;
  int load_share_points = 0;
  double gravity = 9.81;
};

/// What a model file says besides the learner.
struct ModelInfo {
  std::string learner, spec;
  SplineLayout layout;
  std::string robot_hash, problem_hash, cost;
  double ks_min = 0, ks_max = 0, kt_min = 0, kt_max = 0;
  int train_samples = 0;
  double cv_mse = std::nan("");
  std::string urdf_text, config_text, created_by;
  /// Per training sample (empty in files written before they were recorded): where to start
  /// the collocation of a polish near it.
  std::vector<SampleCollocation> collocations;
  StepLayout step;
};

/// The model file's bytes for a trained learner (outputs = z_dim + w_dim, checked).
std::string serializeModel(const Learner& learner, const ModelInfo& info);
void writeModelFile(const std::string& path, const Learner& learner, const ModelInfo& info);

class Predictor {
 public:
  /// Reads and checks a model file; throws ModelFileError naming the file and the problem.
  static Predictor load(const std::string& path);
  static Predictor fromBytes(const std::string& bytes, const std::string& source = "model");

  const ModelInfo& info() const { return info_; }
  int zDim() const { return info_.layout.z_dim; }
  int wDim() const { return info_.layout.w_dim; }
  int pDim() const { return info_.layout.p_dim; }
  int outputs() const { return zDim() + wDim(); }
  bool inRange(const Eigen::Vector2d& k, double slack = 1e-9) const;

  /// x = [z; w] (outputs() entries, preallocated). No allocation.
  void predict(const Eigen::Vector2d& k, Eigen::Ref<Eigen::VectorXd> x) const;
  /// x as above and p = P z + p0 (pDim() entries). No allocation.
  void predict(const Eigen::Vector2d& k, Eigen::Ref<Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> p) const;
  /// The added collocation times of the training sample nearest to k (distance in units of
  /// the trained range); empty when the file records none.
  const std::vector<double>& collocation(const Eigen::Vector2d& k) const;
  /// That sample's collocation record; nullptr when the file records none.
  const SampleCollocation* nearestSample(const Eigen::Vector2d& k) const;
  const spline::CyclicSubspace& cyclic() const { return *cyclic_; }
  const spline::SplineTrajectory& trajectory() const { return *trajectory_; }
  const Learner& learner() const { return *learner_; }

  /// Throw ModelFileError unless the model was trained for this robot (URDF text) or this
  /// problem (config text), naming both hashes.
  void checkRobot(const std::string& urdf_text) const;
  void checkProblem(const std::string& config_text) const;

 private:
  ModelInfo info_;
  std::shared_ptr<const Learner> learner_;
  std::shared_ptr<const spline::SplineTrajectory> trajectory_;
  std::shared_ptr<const spline::CyclicSubspace> cyclic_;
};

std::string hashHex(const std::string& text);  //!< FNV-1a 64 as 16 hex digits

}  // namespace gaitsweep::learn
