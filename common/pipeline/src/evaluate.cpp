#include <algorithm>
#include <chrono>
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

CvResult crossValidate(const Dataset& data, const Problem& problem, const CvPlan& plan, const learn::LearnerSpec& spec,
                       int axis, int stride, bool score) {
  const std::vector<int> line = axis >= 0 ? gridLine(data.K, axis) : std::vector<int>(data.size(), 0);
  const config::Setup& setup = *problem.setup;
  CvResult r;
  double sq = 0.0, loss = 0.0;
  long long entries = 0;
  int folds_used = 0;
  Eigen::VectorXd x(data.X.cols());
  for (int f = 0; f < plan.folds; ++f) {
    std::vector<int> train, test;
    for (int i = 0; i < data.size(); ++i) {
      if (plan.fold[i] == f) {
        if (plan.testable[i]) test.push_back(i);
      } else if (axis < 0 || line[i] % stride == 0) {
        train.push_back(i);
      }
    }
    if (test.empty() || static_cast<int>(train.size()) < 2) continue;
    const Dataset tr = data.subset(train);
    const std::unique_ptr<learn::Learner> l = learn::makeLearner(spec);
    l->fit(tr.K, tr.X);
    ++folds_used;
    r.train_samples += static_cast<double>(train.size());
    for (const int i : test) {
      const Eigen::Vector2d k(data.K(i, 0), data.K(i, 1));
      l->predict(k, x);
      const Eigen::VectorXd p = setup.cyclic.toP(x.head(data.nz));
      sq += (p - data.P.row(i).transpose()).squaredNorm();
      entries += p.size();
      ++r.test_samples;
      if (score) {
        const gait::GaitProblem nlp(setup.model, setup.trajectory, setup.cyclic, problem.config.problem,
                                    gait::Task{k[0], k[1]}, problem.cost);
        const gait::Score sc = gait::score(nlp, x);
        loss += (sc.cost - data.cost[i]) / std::max(1e-12, std::abs(data.cost[i]));
        r.max_violation = std::max(r.max_violation, sc.max_violation);
        r.max_violation_dense = std::max(r.max_violation_dense, sc.max_violation_dense);
      }
    }
  }
  if (r.test_samples == 0) throw std::invalid_argument("cross-validation has no test point (is the edge zone too wide?)");
  r.mse = sq / static_cast<double>(entries);
  r.optimality_loss = score ? loss / r.test_samples : std::nan("");
  if (!score) r.max_violation = r.max_violation_dense = std::nan("");
  r.train_samples /= std::max(1, folds_used);
  return r;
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

EvaluationReport evaluate(store::Store& db, const Problem& problem, const EvaluateOptions& o, const Log& log) {
  const auto say = [&](const std::string& s) {
    if (log) log(s);
  };
  const Dataset data = loadDataset(db, problem);
  const CvPlan plan = planFolds(data, o.folds, o.edge, o.seed);
  EvaluationReport report;
  // Curation's rows and those of learners not evaluated now are kept.
  for (const store::EvaluationRow& r : db.evaluations())
    if (r.study == "curation" || std::find(o.learners.begin(), o.learners.end(), r.learner) == o.learners.end())
      report.rows.push_back(r);
  report.overall.cv_mse = std::numeric_limits<double>::infinity();
  char buf[256];
  for (const std::string& kind : o.learners) {
    LearnerResult best{learn::LearnerSpec{}, std::numeric_limits<double>::infinity()};
    std::size_t best_row = 0;
    for (learn::LearnerSpec spec : hyperparameterGrid(kind, o.quick)) {
      spec.threads = o.threads;
      const double t0 = seconds();
      CvResult cv;
      try {
        spec = fixTheta(spec, data);
        cv = crossValidate(data, problem, plan, spec);
      } catch (const std::invalid_argument& e) {  // e.g. more neighbours than a fold's samples
        say("grid search  " + learn::describe(spec) + " skipped: " + e.what());
        continue;
      }
      report.rows.push_back(row("grid_search", spec, cv));
      std::snprintf(buf, sizeof buf, "grid search  %-60s MSE %.3e  (%.1f s)", learn::describe(spec).c_str(), cv.mse,
                    seconds() - t0);
      say(buf);
      if (cv.mse < best.cv_mse) {
        best = {spec, cv.mse};
        best_row = report.rows.size() - 1;
      }
    }
    if (!std::isfinite(best.cv_mse)) {
      say("no setting of " + kind + " could be evaluated on " + std::to_string(data.size()) + " points");
      continue;
    }
    report.rows[best_row].selected = true;
    report.best.push_back(best);
    if (best.cv_mse < report.overall.cv_mse) report.overall = best;
    // The selected setting, scored with the NLP.
    const CvResult cv = crossValidate(data, problem, plan, best.spec, -1, 1, true);
    report.rows.push_back(row("cross_validation", best.spec, cv));
    std::snprintf(buf, sizeof buf, "cross-validation %-56s MSE %.3e  loss %+.2f %%  violation %.2e (dense %.2e)",
                  learn::describe(best.spec).c_str(), cv.mse, 100 * cv.optimality_loss, cv.max_violation,
                  cv.max_violation_dense);
    say(buf);
    // Table II: prediction runtime against the training set size.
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
    // Figs. 4-5: sampling density along k_s and along k_t.
    for (int axis = 0; axis < 2; ++axis) {
      const std::vector<int> line = gridLine(data.K, axis);
      const int lines = *std::max_element(line.begin(), line.end()) + 1;
      for (const int stride : o.density_strides) {
        if (stride < 1 || (lines + stride - 1) / stride < 2) continue;
        CvResult d;
        try {
          d = crossValidate(data, problem, plan, best.spec, axis, stride, true);
        } catch (const std::invalid_argument& e) {
          say("density      " + kind + (axis == 0 ? " ks 1/" : " kt 1/") + std::to_string(stride) + " skipped: " + e.what());
          continue;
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
