#include <algorithm>
#include <chrono>
#include <cstdarg>
#include <cstdio>
#include <functional>
#include <cmath>
#include <optional>
#include <limits>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <sstream>

#include "gaitsweep/gait/problem.hpp"
#include "gaitsweep/gait/solver.hpp"
#include "gaitsweep/learn/gpr.hpp"
#include "gaitsweep/learn/parallel.hpp"
#include "gaitsweep/pipeline/pipeline.hpp"

namespace gaitsweep::pipeline {

namespace {

double seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

/// Rank of every initial-grid point's coordinate among the distinct values of that axis over
/// the grid's points (its grid line); −1 for a point an adaptive round added (on no line).
std::vector<int> gridLine(const Dataset& data, int axis) {
  const Eigen::MatrixXd& K = data.K;
  const auto on_grid = [&](Eigen::Index i) {
    return data.round.size() != static_cast<std::size_t>(K.rows()) || data.round[static_cast<std::size_t>(i)] == 0;
  };
  std::vector<double> values(K.rows());
  for (Eigen::Index i = 0; i < K.rows(); ++i) values[i] = K(i, axis);
  std::vector<double> distinct;
  for (Eigen::Index i = 0; i < K.rows(); ++i)
    if (on_grid(i)) distinct.push_back(values[i]);
  std::sort(distinct.begin(), distinct.end());
  std::vector<double> lines;
  for (const double v : distinct)
    if (lines.empty() || v - lines.back() > 1e-9 * std::max(1.0, std::abs(v))) lines.push_back(v);
  std::vector<int> out(values.size(), -1);
  for (std::size_t i = 0; i < values.size(); ++i)
    if (on_grid(static_cast<Eigen::Index>(i))) out[i] = static_cast<int>(std::lower_bound(lines.begin(), lines.end(), values[i] - 1e-9 * std::max(1.0, std::abs(values[i]))) - lines.begin());
  return out;
}

}  // namespace

CvPlan planFolds(const Dataset& data, int folds, double edge, std::uint64_t seed) {
  const int n = data.size();
  if (folds < 2 || folds > n)
    throw std::invalid_argument("folds = " + std::to_string(folds) + " for " + std::to_string(n) +
                                " points (allowed: 2 to the point count)");
  if (!(edge >= 0.0 && edge < 0.5)) throw std::invalid_argument("edge = " + std::to_string(edge) + " (allowed: [0, 0.5))");
  CvPlan plan;
  plan.folds = folds;
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::mt19937_64 rng(seed);
  std::shuffle(order.begin(), order.end(), rng);
  plan.fold.assign(n, 0);
  for (int i = 0; i < n; ++i) plan.fold[order[i]] = i % folds;
  plan.testable.assign(n, true);
  for (int a = 0; a < 2; ++a) {
    const double lo = data.K.col(a).minCoeff(), hi = data.K.col(a).maxCoeff(), zone = edge * (hi - lo);
    for (int i = 0; i < n; ++i)
      if (data.K(i, a) < lo + zone - 1e-12 || data.K(i, a) > hi - zone + 1e-12) plan.testable[i] = false;
  }
  return plan;
}

using learn::parallelFor;
using learn::threadCount;

Scorers::Scorers(const Dataset& data, const config::Definition& problem, const CvPlan& plan, int threads)
    : by_row_(data.size()) {
  const config::Setup& setup = *problem.setup;
  std::vector<int> rows;
  for (int i = 0; i < data.size(); ++i)
    if (plan.testable[i]) rows.push_back(i);
  parallelFor(static_cast<int>(rows.size()), threadCount(threads), [&](int c) {
    const int i = rows[c];
    by_row_[i] = std::make_unique<gait::Scorer>(setup.model, setup.trajectory, setup.cyclic, problem.config.problem,
                                                gait::Task{data.K(i, 0), data.K(i, 1)}, problem.config.sweep.cost);
  });
}

Scorers::~Scorers() = default;

const gait::Scorer& Scorers::at(int row) const {
  if (row < 0 || row >= static_cast<int>(by_row_.size()) || !by_row_[row])
    throw std::logic_error("pipeline: no scorer for dataset row " + std::to_string(row));
  return *by_row_[row];
}

namespace {

/// Which rows train and test each fold, and where each fold's predictions go.
struct FoldLayout {
  std::vector<std::vector<int>> train, test;
  std::vector<int> first;  //!< slot of each used fold's first prediction (-1: fold unused)
};

/// The layout of a cross-validation, and `out` sized for its predictions.
FoldLayout layoutFolds(const Dataset& data, const CvPlan& plan, int axis, int stride, FoldPredictions& out) {
  const std::vector<int> line = axis >= 0 ? gridLine(data, axis) : std::vector<int>(data.size(), 0);
  FoldLayout L;
  L.train.resize(plan.folds);
  L.test.resize(plan.folds);
  L.first.assign(plan.folds, -1);
  for (int f = 0; f < plan.folds; ++f)
    for (int i = 0; i < data.size(); ++i) {
      if (plan.fold[i] == f) {
        if (plan.testable[i]) L.test[f].push_back(i);
      } else if (axis < 0 || line[i] % stride == 0) {
        L.train[f].push_back(i);
      }
    }
  out = FoldPredictions{};
  for (int f = 0; f < plan.folds; ++f) {
    if (L.test[f].empty() || static_cast<int>(L.train[f].size()) < 2) continue;
    L.first[f] = static_cast<int>(out.row.size());
    for (const int i : L.test[f]) out.row.push_back(i);
    out.train_samples += static_cast<double>(L.train[f].size());
    ++out.folds_used;
  }
  out.x.resize(static_cast<Eigen::Index>(out.row.size()), data.X.cols());
  return L;
}

/// One cell: fold f's model, fitted on its training rows, at its test rows.
void fitFold(const Dataset& data, const FoldLayout& L, const learn::LearnerSpec& spec, int f, FoldPredictions& out) {
  if (L.first[f] < 0) return;
  const Dataset tr = data.subset(L.train[f]);
  const std::unique_ptr<learn::Learner> l = learn::makeLearner(spec);
  l->fit(tr.K, tr.X);
  Eigen::VectorXd x(data.X.cols());
  for (std::size_t t = 0; t < L.test[f].size(); ++t) {
    const int i = L.test[f][t];
    l->predict(Eigen::Vector2d(data.K(i, 0), data.K(i, 1)), x);
    out.x.row(L.first[f] + static_cast<Eigen::Index>(t)) = x.transpose();
  }
}

}  // namespace

FoldPredictions predictFolds(const Dataset& data, const CvPlan& plan, const learn::LearnerSpec& spec, int axis,
                             int stride, int threads) {
  FoldPredictions out;
  const FoldLayout L = layoutFolds(data, plan, axis, stride, out);
  const int n_threads = threadCount(threads);
  learn::LearnerSpec cell = spec;
  if (n_threads > 1) cell.threads = 1;  // the folds are the parallel cells
  parallelFor(plan.folds, n_threads, [&](int f) { fitFold(data, L, cell, f, out); });
  return out;
}

CvResult summarize(const Dataset& data, const config::Definition& problem, const FoldPredictions& pred, const Scorers* scorers,
                   int threads) {
  const config::Setup& setup = *problem.setup;
  const int n = static_cast<int>(pred.row.size());
  if (n == 0) throw std::invalid_argument("cross-validation has no test point (is the edge zone too wide?)");
  CvResult r;
  r.test_samples = n;
  r.train_samples = pred.train_samples / std::max(1, pred.folds_used);
  // Sums in the order of the predictions (folds ascending, rows ascending): the same numbers
  // however many threads computed the parts.
  double sq = 0.0;
  long long entries = 0;
  for (int j = 0; j < n; ++j) {
    const Eigen::VectorXd p = setup.cyclic.toP(pred.x.row(j).head(data.nz).transpose());
    sq += (p - data.P.row(pred.row[j]).transpose()).squaredNorm();
    entries += p.size();
  }
  r.mse = sq / static_cast<double>(entries);
  if (!scorers) {
    r.optimality_loss = r.max_violation = r.max_violation_dense = std::nan("");
    r.median_violation_dense = r.dense_feasible_share = std::nan("");
    return r;
  }
  std::vector<gait::Score> scores(n);
  parallelFor(n, threadCount(threads), [&](int j) {
    scores[j] = scorers->at(pred.row[j]).score(pred.x.row(j).transpose());
  });
  double loss = 0.0;
  std::vector<double> dense(n);
  int feasible = 0;
  for (int j = 0; j < n; ++j) {
    const double c = data.cost[pred.row[j]];
    loss += (scores[j].cost - c) / std::max(1e-12, std::abs(c));
    r.max_violation = std::max(r.max_violation, scores[j].max_violation);
    r.max_violation_dense = std::max(r.max_violation_dense, scores[j].max_violation_dense);
    dense[j] = scores[j].max_violation_dense;
    feasible += dense[j] <= problem.config.problem.dense_tol;
  }
  r.optimality_loss = loss / n;
  if (n > 0) {
    std::sort(dense.begin(), dense.end());
    r.median_violation_dense = n % 2 ? dense[n / 2] : 0.5 * (dense[n / 2 - 1] + dense[n / 2]);
    r.dense_feasible_share = static_cast<double>(feasible) / n;
  }
  return r;
}

CvResult crossValidate(const Dataset& data, const config::Definition& problem, const CvPlan& plan, const learn::LearnerSpec& spec,
                       int axis, int stride, bool score) {
  const FoldPredictions pred = predictFolds(data, plan, spec, axis, stride, 1);
  if (!score) return summarize(data, problem, pred, nullptr, 1);
  const Scorers scorers(data, problem, plan, 1);
  return summarize(data, problem, pred, &scorers, 1);
}

}  // namespace gaitsweep::pipeline

namespace gaitsweep::pipeline {

namespace {

/// GPR's θ by maximum likelihood on the whole dataset, then fixed in the folds (the fold
/// models would otherwise each rerun the search; θ describes the data's smoothness, which
/// the folds share).
learn::LearnerSpec fixTheta(const learn::LearnerSpec& spec, const Dataset& data) {
  if (spec.kind != "gpr" || !spec.optimize_theta) return spec;
  learn::GprLearner g(learn::gprOptions(spec));
  g.fit(data.K, data.X);
  learn::LearnerSpec fixed = spec;
  fixed.optimize_theta = false;
  fixed.theta0 = g.theta()[0];
  fixed.theta0_kt = g.theta()[1];
  return fixed;
}

store::EvaluationRow row(const std::string& study, const learn::LearnerSpec& spec, const CvResult& cv) {
  store::EvaluationRow r;
  r.study = study;
  r.learner = spec.kind;
  r.spec = learn::describe(spec);
  r.train_samples = static_cast<int>(std::lround(cv.train_samples));
  r.test_samples = cv.test_samples;
  r.mse = cv.mse;
  r.optimality_loss = cv.optimality_loss;
  r.max_violation = cv.max_violation;
  r.max_violation_dense = cv.max_violation_dense;
  r.predict_seconds = std::nan("");
  return r;
}

/// Mean wall time of one single-point prediction, over the training range.
double predictionSeconds(const learn::Learner& l, const Dataset& data) {
  Eigen::VectorXd out(l.outputs());
  const int n = data.size();
  volatile double sink = 0.0;  // keeps the predictions from being optimized away
  int reps = 0;
  const double t0 = seconds();
  double t = t0;
  do {
    for (int i = 0; i < n; ++i) {
      l.predict(Eigen::Vector2d(data.K(i, 0) + 1e-3, data.K(i, 1) + 1e-3), out);
      sink = sink + out[0];
    }
    reps += n;
    t = seconds();
  } while (t - t0 < 0.2);
  return (t - t0) / reps;
}

}  // namespace

namespace {

/// One grid-search cell: a setting's cross-validation (its fold predictions kept for the
/// scored run of the selected setting).
/// Whether (violation a, MSE a) ranks before (violation b, MSE b) when selecting by violation:
/// the lower violation (an unscored, NaN, or non-finite one last), equal ones by the lower MSE.
bool lessViolating(double violation_a, double mse_a, double violation_b, double mse_b) {
  const auto rank = [](double v) { return std::isfinite(v) ? v : INFINITY; };
  return rank(violation_a) < rank(violation_b) || (rank(violation_a) == rank(violation_b) && mse_a < mse_b);
}

struct SettingRun {
  learn::LearnerSpec spec;
  FoldPredictions predictions;
  CvResult cv;
  std::optional<CvResult> scored;  //!< its predictions scored with the NLP (select = violation)
  std::string skipped;  //!< why it could not be evaluated ("" when it was)
  double seconds = 0.0;
};

std::vector<SettingRun> gridSearch(const Dataset& data, const config::Definition& problem, const CvPlan& plan,
                                   const std::vector<learn::LearnerSpec>& grid, int threads) {
  const int n = static_cast<int>(grid.size());
  std::vector<SettingRun> runs(n);
  // GPR's θ per setting first (on the whole dataset), then every (setting, fold) is a cell:
  // settings differ a lot in cost (an SVR with C = 100 takes 40 times one with C = 1), folds
  // do not, so these cells keep the cores busy to the end.
  parallelFor(n, threads, [&](int c) {
    runs[c].spec = grid[c];
    if (threads > 1) runs[c].spec.threads = 1;
    const double t0 = seconds();
    try {
      runs[c].spec = fixTheta(runs[c].spec, data);
    } catch (const std::invalid_argument& e) {
      runs[c].skipped = e.what();
    }
    runs[c].seconds = seconds() - t0;
  });
  FoldPredictions shape;
  const FoldLayout L = layoutFolds(data, plan, -1, 1, shape);
  for (SettingRun& run : runs) run.predictions = shape;
  std::vector<std::string> errors(static_cast<std::size_t>(n) * plan.folds);
  std::vector<double> cell_seconds(errors.size(), 0.0);
  parallelFor(n * plan.folds, threads, [&](int cell) {
    const int c = cell / plan.folds, f = cell % plan.folds;
    if (!runs[c].skipped.empty()) return;
    const double t0 = seconds();
    try {
      fitFold(data, L, runs[c].spec, f, runs[c].predictions);
    } catch (const std::invalid_argument& e) {  // e.g. more neighbours than a fold's samples
      errors[cell] = e.what();
    }
    cell_seconds[cell] = seconds() - t0;
  });
  for (int c = 0; c < n; ++c) {
    SettingRun& run = runs[c];
    for (int f = 0; f < plan.folds; ++f) {
      run.seconds += cell_seconds[c * plan.folds + f];
      if (run.skipped.empty() && !errors[c * plan.folds + f].empty()) run.skipped = errors[c * plan.folds + f];
    }
    if (run.skipped.empty()) {
      try {
        run.cv = summarize(data, problem, run.predictions, nullptr, 1);
      } catch (const std::invalid_argument& e) {
        run.skipped = e.what();
      }
    }
    run.spec.threads = grid[c].threads;
  }
  return runs;
}

}  // namespace

namespace {

/// What one evaluation shares: the data, the folds, the scorers, the log and the report.
struct Evaluation {
  const Dataset& data;
  const config::Definition& problem;
  const EvaluateOptions& o;
  const CvPlan& plan;
  const Scorers& scorers;
  int threads;
  const Log& log;
  EvaluationReport& report;
  mutable int done = 0;
  int total = 0;

  void step(int n = 1) const {
    done += n;
    if (o.progress) o.progress(std::min(done, total), total);
  }

  void say(const char* format, ...) const __attribute__((format(printf, 2, 3))) {
    if (!log) return;
    char buf[320];
    va_list args;
    va_start(args, format);
    std::vsnprintf(buf, sizeof buf, format, args);
    va_end(args);
    log(buf);
  }

  /// The grid search of one kind; the selected run (nullptr when no setting could be evaluated).
  const SettingRun* searchGrid(const std::string& kind, std::vector<SettingRun>& runs) const {
    std::vector<learn::LearnerSpec> grid = learn::hyperparameterGrid(kind, o.quick);
    for (learn::LearnerSpec& spec : grid) spec.threads = o.threads;
    runs = gridSearch(data, problem, plan, grid, threads);
    step(static_cast<int>(grid.size()));
    const SettingRun* best = nullptr;
    std::size_t best_row = 0;
    const bool by_violation = o.select == "violation";
    for (SettingRun& run : runs) {
      if (!run.skipped.empty()) {
        say("grid search  %s skipped: %s", learn::describe(run.spec).c_str(), run.skipped.c_str());
        continue;
      }
      // By violation every setting is scored with the NLP, and its row holds the scores.
      if (by_violation) run.scored = summarize(data, problem, run.predictions, &scorers, threads);
      store::EvaluationRow r = row("grid_search", run.spec, run.scored ? *run.scored : run.cv);
      r.mse = run.cv.mse;
      report.rows.push_back(r);
      say("grid search  %-60s MSE %.3e  (%.1f s)%s", learn::describe(run.spec).c_str(), run.cv.mse, run.seconds,
          run.scored ? ("  violation " + std::to_string(run.scored->max_violation_dense)).c_str() : "");
      if (!best || (by_violation ? violationFirst(run, *best) : run.cv.mse < best->cv.mse))
        best = &run, best_row = report.rows.size() - 1;
    }
    if (best) report.rows[best_row].selected = true;
    return best;
  }

  /// By violation: the lower max dense violation of the scored predictions, then the lower MSE.
  static bool violationFirst(const SettingRun& a, const SettingRun& b) {
    return lessViolating(a.scored ? a.scored->max_violation_dense : NAN, a.cv.mse,
                         b.scored ? b.scored->max_violation_dense : NAN, b.cv.mse);
  }

  /// The selected setting, scored with the NLP (its grid-search fold models' predictions).
  CvResult scoreSelected(const SettingRun& best) const {
    const CvResult cv = best.scored ? *best.scored : summarize(data, problem, best.predictions, &scorers, threads);
    report.rows.push_back(row("cross_validation", best.spec, cv));
    step();
    say("cross-validation %-56s MSE %.3e  loss %+.2f %%  violation %.2e (dense %.2e, median %.2e, %.0f %% within "
        "dense_tol)",
        learn::describe(best.spec).c_str(), cv.mse, 100 * cv.optimality_loss, cv.max_violation,
        cv.max_violation_dense, cv.median_violation_dense, 100 * cv.dense_feasible_share);
    return cv;
  }

  /// Table II: prediction runtime against the training set size (one at a time, alone).
  void runtimeStudy(const learn::LearnerSpec& spec) const {
    for (const int size : o.runtime_sizes) {
      if (size > data.size() || size < 2) continue;
      std::vector<int> rows;
      for (int i = 0; i < size; ++i) rows.push_back(static_cast<int>(static_cast<long long>(i) * data.size() / size));
      const Dataset sub = data.subset(rows);
      const std::unique_ptr<learn::Learner> l = learn::makeLearner(spec);
      l->fit(sub.K, sub.X);
      store::EvaluationRow r;
      r.study = "runtime";
      r.learner = spec.kind;
      r.spec = learn::describe(spec);
      r.train_samples = size;
      r.mse = r.optimality_loss = r.max_violation = r.max_violation_dense = std::nan("");
      r.predict_seconds = predictionSeconds(*l, data);
      report.rows.push_back(r);
      say("runtime      %-8s %4d samples: %.3g us per prediction", spec.kind.c_str(), size, 1e6 * r.predict_seconds);
    }
  }

  /// Figs. 4-5: sampling density along k_s and along k_t (every line kept: `full`).
  void densityStudy(const learn::LearnerSpec& spec, const CvResult& full) const {
    for (int axis = 0; axis < 2; ++axis) {
      const std::vector<int> line = gridLine(data, axis);
      const int lines = *std::max_element(line.begin(), line.end()) + 1;
      const char* name = axis == 0 ? "ks" : "kt";
      for (const int stride : o.density_strides) {
        if (stride < 1 || (lines + stride - 1) / stride < 2) continue;
        step();
        CvResult d = full;
        try {
          if (stride > 1)
            d = summarize(data, problem, predictFolds(data, plan, spec, axis, stride, threads), &scorers, threads);
        } catch (const std::invalid_argument& e) {
          say("density      %s %s 1/%d skipped: %s", spec.kind.c_str(), name, stride, e.what());
          continue;
        }
        store::EvaluationRow r = row("density", spec, d);
        r.axis = name;
        r.density = 1.0 / stride;
        report.rows.push_back(r);
        say("density      %-8s %s 1/%d: MSE %.3e  loss %+.2f %%  violation %.2e (dense %.2e)", spec.kind.c_str(), name,
            stride, d.mse, 100 * d.optimality_loss, d.max_violation, d.max_violation_dense);
      }
    }
  }

  void learner(const std::string& kind) const {
    const double t0 = seconds();
    std::vector<SettingRun> runs;
    const SettingRun* best = searchGrid(kind, runs);
    if (!best) {
      say("no setting of %s could be evaluated on %d points", kind.c_str(), data.size());
      return;
    }
    const CvResult cv = scoreSelected(*best);
    report.best.push_back({best->spec, best->cv.mse, cv.max_violation_dense});
    const LearnerResult& b = report.best.back();
    const LearnerResult& o_best = report.overall;
    const bool better = o.select == "violation"
                            ? lessViolating(b.cv_max_violation_dense, b.cv_mse, o_best.cv_max_violation_dense, o_best.cv_mse)
                            : b.cv_mse < o_best.cv_mse;
    if (better) report.overall = b;
    runtimeStudy(best->spec);
    densityStudy(best->spec, cv);
    say("evaluated    %-8s in %.1f s", kind.c_str(), seconds() - t0);
  }
};

}  // namespace

bool isSelection(const std::string& select) { return select == "mse" || select == "violation"; }

EvaluationReport evaluate(store::Store& db, const config::Definition& problem, const EvaluateOptions& o, const Log& log) {
  if (!isSelection(o.select))
    throw std::invalid_argument("evaluate: selection '" + o.select + "' is unknown; allowed: mse, violation");
  const Dataset data = loadDataset(db, problem);
  const CvPlan plan = planFolds(data, o.folds, o.edge, o.seed);
  const int threads = threadCount(o.threads);
  // The NLPs of the test points, built once for every scored run of every learner.
  const Scorers scorers(data, problem, plan, threads);
  EvaluationReport report;
  // Curation's rows and those of learners not evaluated now are kept.
  for (const store::EvaluationRow& r : db.evaluations())
    if (r.study == "curation" || std::find(o.learners.begin(), o.learners.end(), r.learner) == o.learners.end())
      report.rows.push_back(r);
  report.overall.cv_mse = std::numeric_limits<double>::infinity();
  report.overall.cv_max_violation_dense = std::numeric_limits<double>::infinity();
  report.selected_by = o.select;
  int total = 0;
  for (const std::string& kind : o.learners)
    total += static_cast<int>(learn::hyperparameterGrid(kind, o.quick).size()) + 1 + 2 * static_cast<int>(o.density_strides.size());
  const Evaluation e{data, problem, o, plan, scorers, threads, log, report, 0, total};
  if (o.progress) o.progress(0, total);
  for (const std::string& kind : o.learners) e.learner(kind);
  if (o.progress) o.progress(total, total);
  db.replaceEvaluations(report.rows, store::now());
  return report;
}

}  // namespace gaitsweep::pipeline
