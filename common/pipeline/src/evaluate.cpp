#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <sstream>

#include "gaitsweep/gait/problem.hpp"
#include "gaitsweep/gait/solver.hpp"
#include "gaitsweep/learn/gpr.hpp"
#include "gaitsweep/pipeline/pipeline.hpp"

namespace gaitsweep::pipeline {

namespace {

double seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

/// Rank of every point's coordinate among the distinct values of that axis (its grid line).
std::vector<int> gridLine(const Eigen::MatrixXd& K, int axis) {
  std::vector<double> values(K.rows());
  for (Eigen::Index i = 0; i < K.rows(); ++i) values[i] = K(i, axis);
  std::vector<double> distinct = values;
  std::sort(distinct.begin(), distinct.end());
  std::vector<double> lines;
  for (const double v : distinct)
    if (lines.empty() || v - lines.back() > 1e-9 * std::max(1.0, std::abs(v))) lines.push_back(v);
  std::vector<int> out(values.size());
  for (std::size_t i = 0; i < values.size(); ++i)
    out[i] = static_cast<int>(std::lower_bound(lines.begin(), lines.end(), values[i] - 1e-9 * std::max(1.0, std::abs(values[i]))) - lines.begin());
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

namespace {

int threadCount(int requested) {
  return requested > 0 ? requested : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

/// fn(i) for every i in [0, n) on `threads` threads (1: in order, inline). Cells write only
/// their own slots; the first exception is rethrown once all threads have stopped.
void parallelFor(int n, int threads, const std::function<void(int)>& fn) {
  if (threads <= 1 || n <= 1) {
    for (int i = 0; i < n; ++i) fn(i);
    return;
  }
  std::atomic<int> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  const auto work = [&] {
    for (int i = next++; i < n; i = next++) {
      try {
        fn(i);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next = n;  // no new cells
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::min(threads, n); ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace

Scorers::Scorers(const Dataset& data, const Problem& problem, const CvPlan& plan, int threads)
    : by_row_(data.size()) {
  const config::Setup& setup = *problem.setup;
  std::vector<int> rows;
  for (int i = 0; i < data.size(); ++i)
    if (plan.testable[i]) rows.push_back(i);
  parallelFor(static_cast<int>(rows.size()), threadCount(threads), [&](int c) {
    const int i = rows[c];
    by_row_[i] = std::make_unique<gait::Scorer>(setup.model, setup.trajectory, setup.cyclic, problem.config.problem,
                                                gait::Task{data.K(i, 0), data.K(i, 1)}, problem.cost);
  });
}

Scorers::~Scorers() = default;

const gait::Scorer& Scorers::at(int row) const {
  if (row < 0 || row >= static_cast<int>(by_row_.size()) || !by_row_[row])
    throw std::logic_error("pipeline: no scorer for dataset row " + std::to_string(row));
  return *by_row_[row];
}

FoldPredictions predictFolds(const Dataset& data, const CvPlan& plan, const learn::LearnerSpec& spec, int axis,
                             int stride, int threads) {
  const std::vector<int> line = axis >= 0 ? gridLine(data.K, axis) : std::vector<int>(data.size(), 0);
  std::vector<std::vector<int>> train(plan.folds), test(plan.folds);
  for (int f = 0; f < plan.folds; ++f)
    for (int i = 0; i < data.size(); ++i) {
      if (plan.fold[i] == f) {
        if (plan.testable[i]) test[f].push_back(i);
      } else if (axis < 0 || line[i] % stride == 0) {
        train[f].push_back(i);
      }
    }
  FoldPredictions out;
  std::vector<int> first(plan.folds, -1);  // each used fold's first slot
  for (int f = 0; f < plan.folds; ++f) {
    if (test[f].empty() || static_cast<int>(train[f].size()) < 2) continue;
    first[f] = static_cast<int>(out.row.size());
    for (const int i : test[f]) out.row.push_back(i);
    out.train_samples += static_cast<double>(train[f].size());
    ++out.folds_used;
  }
  out.x.resize(static_cast<Eigen::Index>(out.row.size()), data.X.cols());
  const int n_threads = threadCount(threads);
  learn::LearnerSpec cell = spec;
  if (n_threads > 1) cell.threads = 1;  // the folds are the parallel cells
  parallelFor(plan.folds, n_threads, [&](int f) {
    if (first[f] < 0) return;
    const Dataset tr = data.subset(train[f]);
    const std::unique_ptr<learn::Learner> l = learn::makeLearner(cell);
    l->fit(tr.K, tr.X);
    Eigen::VectorXd x(data.X.cols());
    for (std::size_t t = 0; t < test[f].size(); ++t) {
      const int i = test[f][t];
      l->predict(Eigen::Vector2d(data.K(i, 0), data.K(i, 1)), x);
      out.x.row(first[f] + static_cast<Eigen::Index>(t)) = x.transpose();
    }
  });
  return out;
}

CvResult summarize(const Dataset& data, const Problem& problem, const FoldPredictions& pred, const Scorers* scorers,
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
    return r;
  }
  std::vector<gait::Score> scores(n);
  parallelFor(n, threadCount(threads), [&](int j) {
    scores[j] = scorers->at(pred.row[j]).score(pred.x.row(j).transpose());
  });
  double loss = 0.0;
  for (int j = 0; j < n; ++j) {
    const double c = data.cost[pred.row[j]];
    loss += (scores[j].cost - c) / std::max(1e-12, std::abs(c));
    r.max_violation = std::max(r.max_violation, scores[j].max_violation);
    r.max_violation_dense = std::max(r.max_violation_dense, scores[j].max_violation_dense);
  }
  r.optimality_loss = loss / n;
  return r;
}

CvResult crossValidate(const Dataset& data, const Problem& problem, const CvPlan& plan, const learn::LearnerSpec& spec,
                       int axis, int stride, bool score) {
  const FoldPredictions pred = predictFolds(data, plan, spec, axis, stride, 1);
  if (!score) return summarize(data, problem, pred, nullptr, 1);
  const Scorers scorers(data, problem, plan, 1);
  return summarize(data, problem, pred, &scorers, 1);
}

}  // namespace gaitsweep::pipeline

namespace gaitsweep::pipeline {

std::vector<learn::LearnerSpec> hyperparameterGrid(const std::string& kind, bool quick) {
  std::vector<learn::LearnerSpec> grid;
  learn::LearnerSpec base;
  base.kind = kind;
  if (kind == "knn") {
    for (const char* w : {"uniform", "distance"})
      for (int n = 1; n <= 7; ++n) {
        if (quick && n != 1 && n != 5) continue;
        learn::LearnerSpec s = base;
        s.neighbors = n;
        s.weights = w;
        grid.push_back(s);
      }
  } else if (kind == "tree") {
    for (const int d : {3, 4, 5, 6, 7, 0}) {
      if (quick && d != 3 && d != 5) continue;
      learn::LearnerSpec s = base;
      s.max_depth = d;
      grid.push_back(s);
    }
  } else if (kind == "poly") {
    for (int d = 1; d <= 7; ++d)
      for (const double a : {1e-6, 1e-3, 1e-1}) {
        if (quick && ((d != 3 && d != 5) || a != 1e-6)) continue;
        learn::LearnerSpec s = base;
        s.degree = d;
        s.alpha = a;
        grid.push_back(s);
      }
  } else if (kind == "epssvr" || kind == "nusvr") {
    // Bounded: libsvm's time grows steeply with C on these smooth targets (one nu-SVR fit with
    // C = 1e3, the paper's setting, takes about 6 min on 2 cores for 242 points x 178 outputs).
    const bool eps = kind == "epssvr";
    const std::vector<double> Cs = eps ? std::vector<double>{1.0, 10.0, 100.0} : std::vector<double>{1.0, 10.0};
    const std::vector<double> vs = eps ? std::vector<double>{0.01, 0.1} : std::vector<double>{0.25, 0.473, 0.75};
    for (const char* kernel : {"rbf", "poly"})
      for (const double C : Cs)
        for (const double v : vs) {
          if (std::string(kernel) == "poly" && C != 1.0) continue;
          if (quick && (std::string(kernel) != "rbf" || C != 10.0 || (v != 0.1 && v != 0.473))) continue;
          learn::LearnerSpec s = base;
          s.kernel = kernel;
          s.C = C;
          (eps ? s.epsilon : s.nu) = v;
          s.gamma = 0.5;
          s.kernel_degree = 3;
          grid.push_back(s);
        }
  } else if (kind == "gpr") {
    for (const char* c : {"squared_exponential", "absolute_exponential", "cubic", "linear"})
      for (const double nugget : {1e-3, 1e-2, 3e-2, 1e-1}) {
        if (quick && (std::string(c) != "squared_exponential" || nugget != 1e-2)) continue;
        learn::LearnerSpec s = base;
        s.correlation = c;
        s.nugget = nugget;
        s.restarts = quick ? 0 : 2;
        grid.push_back(s);
      }
  } else {
    throw std::invalid_argument("learner = " + kind + " (allowed: knn, tree, poly, epssvr, nusvr, gpr)");
  }
  return grid;
}

namespace {

/// GPR's θ by maximum likelihood on the whole dataset, then fixed in the folds (the fold
/// models would otherwise each rerun the search; θ describes the data's smoothness, which
/// the folds share).
learn::LearnerSpec fixTheta(const learn::LearnerSpec& spec, const Dataset& data) {
  if (spec.kind != "gpr" || !spec.optimize_theta) return spec;
  learn::GprOptions o;
  o.correlation = learn::correlationFromName(spec.correlation);
  o.nugget = spec.nugget;
  o.theta0 = Eigen::Vector2d(spec.theta0, spec.theta0_kt > 0 ? spec.theta0_kt : spec.theta0);
  o.theta_lower = spec.theta_lower;
  o.theta_upper = spec.theta_upper;
  o.restarts = spec.restarts;
  o.seed = spec.seed;
  learn::GprLearner g(o);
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
struct SettingRun {
  learn::LearnerSpec spec;
  FoldPredictions predictions;
  CvResult cv;
  std::string skipped;  //!< why it could not be evaluated ("" when it was)
  double seconds = 0.0;
};

std::vector<SettingRun> gridSearch(const Dataset& data, const Problem& problem, const CvPlan& plan,
                                   const std::vector<learn::LearnerSpec>& grid, int threads) {
  std::vector<SettingRun> runs(grid.size());
  parallelFor(static_cast<int>(grid.size()), threads, [&](int c) {
    SettingRun& run = runs[c];
    run.spec = grid[c];
    if (threads > 1) run.spec.threads = 1;  // settings are the parallel cells
    const double t0 = seconds();
    try {
      run.spec = fixTheta(run.spec, data);
      run.predictions = predictFolds(data, plan, run.spec, -1, 1, 1);
      run.cv = summarize(data, problem, run.predictions, nullptr, 1);
    } catch (const std::invalid_argument& e) {  // e.g. more neighbours than a fold's samples
      run.skipped = e.what();
    }
    run.spec.threads = grid[c].threads;
    run.seconds = seconds() - t0;
  });
  return runs;
}

}  // namespace

EvaluationReport evaluate(store::Store& db, const Problem& problem, const EvaluateOptions& o, const Log& log) {
  const auto say = [&](const std::string& s) {
    if (log) log(s);
  };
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
  char buf[256];
  for (const std::string& kind : o.learners) {
    std::vector<learn::LearnerSpec> grid = hyperparameterGrid(kind, o.quick);
    for (learn::LearnerSpec& spec : grid) spec.threads = o.threads;
    const std::vector<SettingRun> runs = gridSearch(data, problem, plan, grid, threads);
    LearnerResult best{learn::LearnerSpec{}, std::numeric_limits<double>::infinity()};
    std::size_t best_row = 0;
    const SettingRun* best_run = nullptr;
    for (const SettingRun& run : runs) {
      if (!run.skipped.empty()) {
        say("grid search  " + learn::describe(run.spec) + " skipped: " + run.skipped);
        continue;
      }
      report.rows.push_back(row("grid_search", run.spec, run.cv));
      std::snprintf(buf, sizeof buf, "grid search  %-60s MSE %.3e  (%.1f s)", learn::describe(run.spec).c_str(),
                    run.cv.mse, run.seconds);
      say(buf);
      if (run.cv.mse < best.cv_mse) {
        best = {run.spec, run.cv.mse};
        best_row = report.rows.size() - 1;
        best_run = &run;
      }
    }
    if (!best_run) {
      say("no setting of " + kind + " could be evaluated on " + std::to_string(data.size()) + " points");
      continue;
    }
    report.rows[best_row].selected = true;
    report.best.push_back(best);
    if (best.cv_mse < report.overall.cv_mse) report.overall = best;
    // The selected setting, scored with the NLP (its grid-search fold models' predictions).
    const CvResult cv = summarize(data, problem, best_run->predictions, &scorers, threads);
    report.rows.push_back(row("cross_validation", best.spec, cv));
    std::snprintf(buf, sizeof buf, "cross-validation %-56s MSE %.3e  loss %+.2f %%  violation %.2e (dense %.2e)",
                  learn::describe(best.spec).c_str(), cv.mse, 100 * cv.optimality_loss, cv.max_violation,
                  cv.max_violation_dense);
    say(buf);
    // Table II: prediction runtime against the training set size (one at a time, alone).
    for (const int size : o.runtime_sizes) {
      if (size > data.size() || size < 2) continue;
      std::vector<int> rows;
      for (int i = 0; i < size; ++i) rows.push_back(static_cast<int>(static_cast<long long>(i) * data.size() / size));
      const Dataset sub = data.subset(rows);
      const std::unique_ptr<learn::Learner> l = learn::makeLearner(best.spec);
      l->fit(sub.K, sub.X);
      store::EvaluationRow r;
      r.study = "runtime";
      r.learner = kind;
      r.spec = learn::describe(best.spec);
      r.train_samples = size;
      r.mse = r.optimality_loss = r.max_violation = r.max_violation_dense = std::nan("");
      r.predict_seconds = predictionSeconds(*l, data);
      report.rows.push_back(r);
      std::snprintf(buf, sizeof buf, "runtime      %-8s %4d samples: %.3g us per prediction", kind.c_str(), size,
                    1e6 * r.predict_seconds);
      say(buf);
    }
    // Figs. 4-5: sampling density along k_s and along k_t (every line kept: the run above).
    for (int axis = 0; axis < 2; ++axis) {
      const std::vector<int> line = gridLine(data.K, axis);
      const int lines = *std::max_element(line.begin(), line.end()) + 1;
      for (const int stride : o.density_strides) {
        if (stride < 1 || (lines + stride - 1) / stride < 2) continue;
        CvResult d = cv;
        if (stride > 1) {
          try {
            d = summarize(data, problem, predictFolds(data, plan, best.spec, axis, stride, threads), &scorers, threads);
          } catch (const std::invalid_argument& e) {
            say("density      " + kind + (axis == 0 ? " ks 1/" : " kt 1/") + std::to_string(stride) + " skipped: " +
                e.what());
            continue;
          }
        }
        store::EvaluationRow r = row("density", best.spec, d);
        r.axis = axis == 0 ? "ks" : "kt";
        r.density = 1.0 / stride;
        report.rows.push_back(r);
        std::snprintf(buf, sizeof buf, "density      %-8s %s 1/%d: MSE %.3e  loss %+.2f %%  violation %.2e (dense %.2e)",
                      kind.c_str(), r.axis.c_str(), stride, d.mse, 100 * d.optimality_loss, d.max_violation,
                      d.max_violation_dense);
        say(buf);
      }
    }
  }
  db.replaceEvaluations(report.rows, std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count());
  return report;
}

}  // namespace gaitsweep::pipeline
