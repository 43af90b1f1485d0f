#pragma once
/// \file
/// `gaitsweep walk`: a sequence of steps planned from a model (each gait predicted, optionally
/// polished; the switches blended per eq. 10 or optimized) and walked in Simbody, with the
/// verdict per step.

#include <optional>
#include <string>
#include <vector>

#include "gaitsweep/gait/task.hpp"
#include "gaitsweep/learn/model_file.hpp"
#include "gaitsweep/model/model.hpp"
#include "gaitsweep/plan/walk.hpp"
#include "gaitsweep/polish/polish.hpp"
#include "gaitsweep/sim/rollout.hpp"

namespace gaitsweep::pipeline {

/// "ks,kt;ks,kt;..." (spaces allowed). Throws std::invalid_argument naming the step (counted
/// from 0) and the text that is not a pair of numbers.
std::vector<gait::Task> parseSequence(const std::string& text);
/// A CSV file with the header `ks,kt` and one step per row (blank lines and lines starting with
/// '#' skipped). Throws std::invalid_argument naming the file and the line.
std::vector<gait::Task> readSequenceFile(const std::string& path);

struct WalkOptions {
  bool strict = false;   //!< refuse a step outside the trained range
  bool blend = true;     //!< blend the switches (eq. 10)
  bool polish = false;   //!< polish every step's prediction (each distinct task point once)
  polish::PolishOptions polish_options;
  /// Optimize every transition step (polish::Polisher::transition, each distinct switch once)
  /// instead of blending it; a transition whose NLP does not converge is blended.
  bool optimize_transitions = false;
  double dt = 0.001;     //!< plan sample period, s
  bool log = false;      //!< keep the rollout's per-tick log
};

struct WalkOutcome {
  model::Model robot;                 //!< the model file's robot (the walk's frames and its log)
  std::vector<std::string> warnings;  //!< steps outside the trained range, polishes that failed
  /// Per step with WalkOptions::polish: its polish (a failed one leaves the prediction in place).
  std::vector<std::optional<polish::PolishResult>> polished;
  /// Per step with WalkOptions::optimize_transitions: its optimized transition (none for a step
  /// that does not switch gaits; a failed one leaves the blend in place).
  std::vector<std::optional<polish::PolishResult>> transitions;
  plan::WalkPlan plan;
  double plan_seconds = 0.0;    //!< prediction, polish, transitions and blend
  sim::RolloutResult rollout;
};

/// Checks the steps (Planner::check: throws std::invalid_argument naming a bad step, or one
/// outside the trained range with `strict`), plans the walk and rolls it out.
WalkOutcome walkSequence(const learn::Predictor& predictor, const std::vector<gait::Task>& steps,
                         const sim::RolloutOptions& rollout, const WalkOptions& options);

}  // namespace gaitsweep::pipeline
