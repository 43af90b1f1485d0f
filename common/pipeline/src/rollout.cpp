#include "gaitsweep/pipeline/rollout.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "gaitsweep/gait/problem.hpp"
#include "gaitsweep/pipeline/predict.hpp"
#include "gaitsweep/pipeline/status.hpp"

namespace gaitsweep::pipeline {
namespace {

Eigen::VectorXd toVector(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

}  // namespace

GaitToWalk optimalGait(const store::Store& db, double ks, double kt) {
  const std::vector<store::BestRow> best = db.bestPerPoint();
  const auto found = nearest(best, ks, kt);
  if (!found) throw std::invalid_argument("database '" + db.path() + "' holds no converged result to walk");
  const store::BestRow* nearest_row = &best[found->first];
  char where[160];
  std::snprintf(where, sizeof where, "(ks, kt) = (%g, %g)", ks, kt);
  if (std::abs(nearest_row->ks - ks) > 1e-9 || std::abs(nearest_row->kt - kt) > 1e-9) {
    char near[160];
    std::snprintf(near, sizeof near, "; the nearest grid point with a converged result is (%.10g, %.10g)",
                  nearest_row->ks, nearest_row->kt);
    throw std::invalid_argument(std::string(where) + " is not a grid point of database '" + db.path() +
                                "' with a converged result" + near + " (use --model for points off the grid)");
  }
  GaitToWalk g;
  g.source = "optimal";
  g.ks = nearest_row->ks;
  g.kt = nearest_row->kt;
  g.point_id = nearest_row->point_id;
  g.p = toVector(nearest_row->p);
  g.w = toVector(nearest_row->w);
  return g;
}

GaitToWalk predictedGait(const learn::Predictor& predictor, double ks, double kt, bool strict) {
  PredictOptions o;
  o.strict = strict;
  const Prediction r = predictGait(predictor, Eigen::Vector2d(ks, kt), o);
  GaitToWalk g;
  g.source = "predicted";
  g.learner = predictor.info().learner;
  g.spec = predictor.info().spec;
  g.ks = ks;
  g.kt = kt;
  g.p = r.p;
  g.w = r.x.tail(predictor.wDim());
  g.note = r.range_note;
  return g;
}

sim::RolloutResult walkGait(const config::Definition& def, gait::Cost cost, const GaitToWalk& gait,
                            const sim::RolloutOptions& options, bool log) {
  const config::Setup& s = *def.setup;
  const gait::GaitProblem problem(s.model, s.trajectory, s.cyclic, def.config.problem, {gait.ks, gait.kt}, cost);
  const sim::PlannedGait plan = sim::planGait(problem, gait.p, gait.w);
  sim::RolloutRequest request;
  request.log = log;
  return sim::rollout(s.model, plan, options, request);
}

}  // namespace gaitsweep::pipeline
