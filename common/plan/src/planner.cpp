#include "gaitsweep/plan/planner.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace gaitsweep::plan {
namespace {

model::Model robotOf(const learn::Predictor& predictor) {
  const learn::ModelInfo& info = predictor.info();
  if (!(info.step.single_support_ratio > 0.0))
    throw learn::ModelFileError("records no step layout (single support ratio, contact split); "
                                "it was written by an older gaitsweep: train it again (gaitsweep train)");
  try {
    return model::parseModel(info.urdf_text, info.step.gravity);
  } catch (const std::invalid_argument& e) {
    throw learn::ModelFileError(std::string("the model file's robot: ") + e.what());
  }
}

gait::StepPhases phasesOf(const learn::Predictor& predictor) {
  const learn::StepLayout& s = predictor.info().step;
  gait::StepPhases phases(s.single_support_ratio, s.least_squares, s.load_share_points);
  if (phases.numW() != predictor.wDim())
    throw learn::ModelFileError("the model file's step layout has " + std::to_string(phases.numW()) +
                                " load-share parameters, its learner " + std::to_string(predictor.wDim()));
  return phases;
}

}  // namespace

Planner::Planner(const learn::Predictor& predictor, PlanOptions options)
    : predictor_(predictor),
      model_(robotOf(predictor)),
      phases_(phasesOf(predictor)),
      walker_(model_, predictor.trajectory(), phases_, options),
      x_(predictor.outputs()) {}

void Planner::reserve(int steps, double max_kt_s) {
  grow(static_cast<std::size_t>(std::max(steps, 0)));
  walker_.reserve(walk_, steps, max_kt_s);
}

void Planner::grow(std::size_t n) {
  while (pool_.size() < n) {
    StepGait g;
    g.p.resize(predictor_.pDim());
    g.w.resize(predictor_.wDim());
    pool_.push_back(std::move(g));
  }
}

std::vector<std::string> Planner::check(const std::vector<gait::Task>& steps, bool strict) const {
  if (steps.empty()) throw std::invalid_argument("the walk has no step");
  const learn::ModelInfo& info = predictor_.info();
  std::vector<std::string> warnings;
  for (std::size_t n = 0; n < steps.size(); ++n) {
    const gait::Task& t = steps[n];
    char name[96];
    std::snprintf(name, sizeof name, "step %zu (ks %g m, kt %g s)", n, t.ks_m, t.kt_s);
    if (!std::isfinite(t.ks_m) || !std::isfinite(t.kt_s))
      throw std::invalid_argument(std::string(name) + ": not a finite value");
    if (!(t.kt_s > 0.0)) throw std::invalid_argument(std::string(name) + ": the step time must be positive");
    if (t.ks_m < 0.0) throw std::invalid_argument(std::string(name) + ": the stride must not be negative");
    if (t.ks_m < gait::kKsMin || t.ks_m > gait::kKsMax || t.kt_s < gait::kKtMin || t.kt_s > gait::kKtMax) {
      char why[160];
      std::snprintf(why, sizeof why, ": outside the task space (ks in [%g, %g] m, kt in [%g, %g] s)", gait::kKsMin,
                    gait::kKsMax, gait::kKtMin, gait::kKtMax);
      throw std::invalid_argument(std::string(name) + why);
    }
    if (!predictor_.inRange(Eigen::Vector2d(t.ks_m, t.kt_s))) {
      char why[200];
      std::snprintf(why, sizeof why, " is outside the trained range ks [%g, %g], kt [%g, %g]", info.ks_min,
                    info.ks_max, info.kt_min, info.kt_max);
      if (strict) throw std::invalid_argument(std::string(name) + why + "; --strict refuses to extrapolate");
      warnings.push_back(std::string(name) + why);
    }
  }
  return warnings;
}

void Planner::predict(const std::vector<gait::Task>& steps) {
  grow(steps.size());
  count_ = steps.size();
  for (std::size_t i = 0; i < count_; ++i) {
    StepGait& g = pool_[i];
    g.task = steps[i];
    g.p.resize(predictor_.pDim());  // no-ops unless a caller resized them
    g.w.resize(predictor_.wDim());
    predictor_.predict(Eigen::Vector2d(g.task.ks_m, g.task.kt_s), x_, g.p);
    g.w = x_.tail(predictor_.wDim());
    g.transition_p.resize(0);  // a transition belongs to the walk it was optimized for
    g.transition_w.resize(0);
  }
}

const WalkPlan& Planner::blend() {
  walker_.plan(pool_.data(), static_cast<int>(count_), walk_);
  return walk_;
}

const WalkPlan& Planner::plan(const std::vector<gait::Task>& steps) {
  predict(steps);
  return blend();
}

}  // namespace gaitsweep::plan
