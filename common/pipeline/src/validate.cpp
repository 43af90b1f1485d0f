#include "gaitsweep/pipeline/validate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <random>
#include <stdexcept>

#include "gaitsweep/config/config.hpp"
#include "gaitsweep/learn/learner.hpp"

namespace gaitsweep::pipeline {

std::optional<learn::LearnerSpec> selectedSpec(const std::vector<store::EvaluationRow>& rows, const std::string& kind) {
  for (const store::EvaluationRow& r : rows) {
    if (r.study != "grid_search" || !r.selected || r.learner != kind) continue;
    for (const bool quick : {false, true})
      for (learn::LearnerSpec s : learn::hyperparameterGrid(kind, quick)) {
        const std::string d = learn::describe(s);
        if (d == r.spec) return s;
        const std::size_t theta = d.find(" theta=");
        if (theta == std::string::npos || r.spec.compare(0, theta + 7, d, 0, theta + 7) != 0) continue;
        double a = 0.0, b = 0.0;
        char tail = 0;
        if (std::sscanf(r.spec.c_str() + theta + 7, "%lf,%lf%c", &a, &b, &tail) != 2 || !(a > 0) || !(b > 0)) continue;
        s.optimize_theta = false;
        s.theta0 = a;
        s.theta0_kt = b;
        return s;
      }
  }
  return std::nullopt;
}

namespace {

/// The few rollouts whose ZMP-tracking log is kept (the report's Fig. 7): the optimal gait
/// nearest the middle of the task space, the optimal gait of the longest, quickest step, and
/// the best learner's cross-validation prediction at the middle point.
void markLogged(std::vector<store::RolloutPlan>& plans, const std::vector<store::EvaluationRow>& rows) {
  double ks_lo = 1e300, ks_hi = -1e300, kt_lo = 1e300, kt_hi = -1e300;
  for (const store::RolloutPlan& r : plans) {
    ks_lo = std::min(ks_lo, r.ks), ks_hi = std::max(ks_hi, r.ks);
    kt_lo = std::min(kt_lo, r.kt), kt_hi = std::max(kt_hi, r.kt);
  }
  const auto nearest = [&](double ks, double kt, const std::function<bool(const store::RolloutPlan&)>& which) {
    int best = -1;
    double d_best = 1e300;
    for (std::size_t i = 0; i < plans.size(); ++i) {
      if (!which(plans[i])) continue;
      const double d = std::hypot((plans[i].ks - ks) / std::max(ks_hi - ks_lo, 1e-9),
                                  (plans[i].kt - kt) / std::max(kt_hi - kt_lo, 1e-9));
      if (d < d_best) d_best = d, best = static_cast<int>(i);
    }
    if (best >= 0) plans[static_cast<std::size_t>(best)].log = true;
    return best;
  };
  const auto optimal = [](const store::RolloutPlan& r) { return r.source == "optimal"; };
  const int middle = nearest((ks_lo + ks_hi) / 2, (kt_lo + kt_hi) / 2, optimal);
  nearest(ks_hi, kt_lo, optimal);
  std::string learner;
  double mse = 1e300;
  for (const store::EvaluationRow& r : rows)
    if (r.study == "grid_search" && r.selected && r.mse < mse) mse = r.mse, learner = r.learner;
  if (middle < 0 || learner.empty()) return;
  const std::optional<std::int64_t> point = plans[static_cast<std::size_t>(middle)].point_id;
  for (store::RolloutPlan& r : plans)
    if (r.source == "predicted" && r.learner == learner && r.point_id == point &&
        r.key.rfind("cross-validation", 0) == 0) {
      r.log = true;
      break;
    }
}

std::vector<double> toStd(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

}  // namespace

ValidationPlan planValidation(store::Store& db, const sim::RolloutOptions& settings, const ValidationOptions& o,
                              const Log& log) {
  const config::Definition def = sweepDefinition(db);
  const spline::CyclicSubspace& cyclic = def.setup->cyclic;
  std::vector<store::RolloutPlan> plans;
  const auto add = [&](std::string key, double ks, double kt, std::optional<std::int64_t> point,
                       const std::string& source, const std::string& learner, const std::string& spec,
                       std::vector<double> p, std::vector<double> w) {
    store::RolloutPlan r;
    r.key = std::move(key);
    r.ks = ks;
    r.kt = kt;
    r.point_id = point;
    r.source = source;
    r.learner = learner;
    r.spec = spec;
    r.steps = settings.steps;
    r.p = std::move(p);
    r.w = std::move(w);
    plans.push_back(std::move(r));
  };

  ValidationPlan out;
  for (const store::BestRow& b : db.bestPerPoint())
    add("optimal point " + std::to_string(b.point_id), b.ks, b.kt, b.point_id, "optimal", "", "", b.p, b.w);
  out.optimal = static_cast<int>(plans.size());
  if (out.optimal == 0) throw std::invalid_argument("database '" + db.path() + "' has no converged result to walk");

  if (o.predicted) {
    const std::vector<store::EvaluationRow> rows = db.evaluations();
    const Dataset data = loadDataset(db, def);
    const CvPlan cv = planFolds(data, o.evaluation.folds, o.evaluation.edge, o.evaluation.seed);
    for (const std::string& kind : o.evaluation.learners) {
      const std::optional<learn::LearnerSpec> spec = selectedSpec(rows, kind);
      if (!spec) continue;
      const FoldPredictions folds = predictFolds(data, cv, *spec, -1, 1, o.threads);
      const std::string described = learn::describe(*spec);
      for (std::size_t i = 0; i < folds.row.size(); ++i) {
        const int row = folds.row[i];
        const Eigen::VectorXd x = folds.x.row(static_cast<Eigen::Index>(i)).transpose();
        add("cross-validation " + described + " point " + std::to_string(data.point_id[row]), data.K(row, 0),
            data.K(row, 1), data.point_id[row], "predicted", kind, described,
            toStd(cyclic.toP(x.head(data.nz))), toStd(x.tail(data.nw)));
        ++out.cross_validation;
      }
      if (log) {
        char line[200];
        std::snprintf(line, sizeof line, "validation: %zu %s fold predictions (%s)", folds.row.size(), kind.c_str(),
                      described.c_str());
        log(line);
      }
    }
    if (const std::optional<store::ModelRow> model = db.latestModel(); model && o.off_grid_points > 0) {
      const learn::Predictor pred = learn::Predictor::fromBytes(model->bytes, "the database's model");
      const learn::ModelInfo& info = pred.info();
      // Keyed by the model's content: the same model retrained on a resume walks nothing new.
      const std::string model_hash = learn::hashHex(model->bytes);
      std::mt19937_64 rng(o.seed);
      std::uniform_real_distribution<double> ks(info.ks_min, info.ks_max), kt(info.kt_min, info.kt_max);
      Eigen::VectorXd x(pred.outputs()), p(pred.pDim());
      for (int i = 0; i < o.off_grid_points; ++i) {
        const Eigen::Vector2d k(ks(rng), kt(rng));
        pred.predict(k, x, p);
        add("off-grid " + std::to_string(o.seed) + "/" + std::to_string(i) + " model " + model_hash, k[0],
            k[1], std::nullopt, "predicted", info.learner, info.spec, toStd(p), toStd(x.tail(pred.wDim())));
        ++out.off_grid;
      }
    }
  }
  markLogged(plans, db.evaluations());
  out.settings_hash = config::rolloutSettingsHash(settings);
  out.added = db.planRollouts(out.settings_hash, config::rolloutToml(settings), plans, store::now());
  if (log) {
    char line[240];
    std::snprintf(line, sizeof line,
                  "validation: %d optimal, %d cross-validation and %d off-grid rollouts of %d steps (settings %s), %d new",
                  out.optimal, out.cross_validation, out.off_grid, settings.steps, out.settings_hash.c_str(), out.added);
    log(line);
  }
  return out;
}

}  // namespace gaitsweep::pipeline
