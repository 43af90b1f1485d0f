#pragma once
/// \file
/// A model's gait at a task point, as `gaitsweep predict` gives it: the prediction, whether
/// it extrapolates, and on request the NLP's score of it, its polish and its trajectory (CSV).

#include <optional>
#include <string>

#include <Eigen/Core>

#include "gaitsweep/gait/solver.hpp"
#include "gaitsweep/learn/model_file.hpp"
#include "gaitsweep/polish/polish.hpp"

namespace gaitsweep::pipeline {

struct PredictOptions {
  bool strict = false;          //!< refuse a point outside the trained range
  bool score = false;           //!< score the prediction with the model's NLP
  std::string trajectory_path;  //!< write the trajectory CSV here ("": no)
  double dt = 0.01;             //!< its time step, s
  bool polish = false;          //!< polish the prediction (x, p and the trajectory are then the polished ones)
  polish::PolishOptions polish_options;
};

struct Prediction {
  Eigen::VectorXd x;  //!< [z; w]
  Eigen::VectorXd p;  //!< spline parameters
  bool in_range = true;
  std::string range_note;             //!< names the point and the trained range when outside it
  std::optional<gait::Score> score;   //!< with PredictOptions::score (of the plain prediction)
  std::optional<polish::PolishResult> polished;  //!< with PredictOptions::polish
};

/// Throws std::invalid_argument when strict refuses the point, or when the trajectory file
/// cannot be written (naming it).
Prediction predictGait(const learn::Predictor& predictor, const Eigen::Vector2d& k, const PredictOptions& options);

}  // namespace gaitsweep::pipeline
