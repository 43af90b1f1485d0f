#include "gaitsweep/pipeline/predict.hpp"

#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "gaitsweep/config/setup.hpp"
#include "gaitsweep/gait/problem.hpp"
#include "gaitsweep/gait/trajectory.hpp"

namespace gaitsweep::pipeline {

Prediction predictGait(const learn::Predictor& pred, const Eigen::Vector2d& k, const PredictOptions& o) {
  const learn::ModelInfo& info = pred.info();
  Prediction out;
  out.in_range = pred.inRange(k);
  if (!out.in_range) {
    char note[200];
    std::snprintf(note, sizeof note, "(ks, kt) = (%g, %g) is outside the trained range ks [%g, %g], kt [%g, %g]",
                  k[0], k[1], info.ks_min, info.ks_max, info.kt_min, info.kt_max);
    out.range_note = note;
    if (o.strict) throw std::invalid_argument(out.range_note + "; --strict refuses to extrapolate");
  }
  out.x.resize(pred.outputs());
  out.p.resize(pred.pDim());
  pred.predict(k, out.x, out.p);
  if (o.polish) {
    const polish::Polisher polisher(pred, o.polish_options);
    out.polished = polisher.polish(k, out.x);
  }
  if (!o.score && o.trajectory_path.empty()) return out;
  const config::Definition def = config::fromTexts(info.config_text, info.urdf_text, "the model's config");
  const config::Setup& setup = *def.setup;
  const gait::GaitProblem nlp(setup.model, setup.trajectory, setup.cyclic, def.config.problem, {k[0], k[1]},
                              gait::parseCost(info.cost));
  if (o.score) out.score = gait::score(nlp, out.x);
  if (!o.trajectory_path.empty()) nlp.writeTrajectory(o.trajectory_path, out.polished ? out.polished->x : out.x, o.dt);
  return out;
}

}  // namespace gaitsweep::pipeline
