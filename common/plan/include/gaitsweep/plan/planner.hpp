#pragma once
/// \file
/// The step planner a robot program links: a model file's Predictor turned into the reference
/// trajectory of any sequence of steps [(k_s, k_t), ...], each gait predicted in microseconds
/// and the switches blended (walk.hpp: eq. 10 and its time alignment).
///
///     const auto predictor = gaitsweep::learn::Predictor::load("walk.model");
///     gaitsweep::plan::Planner planner(predictor);
///     planner.reserve(20, predictor.info().kt_max);
///     for (const std::string& w : planner.check(steps, false)) log(w);  // extrapolation warnings
///     const gaitsweep::plan::WalkPlan& walk = planner.plan(steps);     // no allocation once sized

#include <string>
#include <vector>

#include "gaitsweep/gait/task.hpp"
#include "gaitsweep/gait/trajectory.hpp"
#include "gaitsweep/learn/model_file.hpp"
#include "gaitsweep/model/model.hpp"
#include "gaitsweep/plan/walk.hpp"

namespace gaitsweep::plan {

class Planner {
 public:
  /// Keeps a reference to `predictor`. Throws learn::ModelFileError when the model file does not
  /// record its step layout (written before it was recorded: train it again) or its robot does
  /// not parse, and std::invalid_argument for bad options.
  explicit Planner(const learn::Predictor& predictor, PlanOptions options = {});
  Planner(const Planner&) = delete;
  Planner& operator=(const Planner&) = delete;

  const learn::Predictor& predictor() const { return predictor_; }
  const model::Model& model() const { return model_; }
  const gait::StepPhases& phases() const { return phases_; }
  const PlanOptions& options() const { return walker_.options(); }

  /// Sizes the buffers for walks of up to `steps` steps of step time at most `max_kt_s`.
  void reserve(int steps, double max_kt_s);

  /// Checks a sequence as `gaitsweep predict` checks a point. Throws std::invalid_argument
  /// naming the step when a value is not finite, the step time is not positive, the stride is
  /// negative, or the point is outside the task space every command accepts; outside the
  /// trained range it returns one warning per such step, or with `strict` throws.
  std::vector<std::string> check(const std::vector<gait::Task>& steps, bool strict) const;

  /// Predicts every step's gait (gait(n); no allocation once sized). Does not check the range:
  /// call check() first.
  void predict(const std::vector<gait::Task>& steps);
  /// Gait n of the last predict() (n < steps()); a caller may replace its p and w (e.g. by
  /// polished ones, same sizes) before blend().
  StepGait& gait(int n) { return pool_[static_cast<std::size_t>(n)]; }
  const StepGait& gait(int n) const { return pool_[static_cast<std::size_t>(n)]; }
  int steps() const { return static_cast<int>(count_); }
  /// Blends the gaits into the walk (WalkPlanner::plan).
  const WalkPlan& blend();
  /// predict() and blend().
  const WalkPlan& plan(const std::vector<gait::Task>& steps);
  const WalkPlan& walk() const { return walk_; }

 private:
  void grow(std::size_t n);

  const learn::Predictor& predictor_;
  model::Model model_;
  gait::StepPhases phases_;
  WalkPlanner walker_;
  std::vector<StepGait> pool_;  //!< grows, never shrinks: the first count_ are the walk's
  std::size_t count_ = 0;
  Eigen::VectorXd x_;
  WalkPlan walk_;
};

}  // namespace gaitsweep::plan
