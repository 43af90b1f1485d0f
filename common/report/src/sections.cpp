// The report's sections, each from the database alone (read-only).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>

#include "gaitsweep/learn/learner.hpp"
#include "gaitsweep/pipeline/pipeline.hpp"
#include "gaitsweep/report/report.hpp"

namespace gaitsweep::report {
namespace {

using nlohmann::json;

/// A number for JSON: NaN and infinities become null (JSON has none).
json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json section(const std::string& name, const std::string& title) {
  return json{{"name", name}, {"title", title}, {"present", false}, {"note", ""},
              {"text", json::array()}, {"tables", json::array()}, {"charts", json::array()}};
}

json absent(json s, const std::string& why) {
  s["present"] = false;
  s["note"] = why;
  return s;
}

json table(const std::string& title, std::vector<std::string> columns) {
  return json{{"title", title}, {"columns", std::move(columns)}, {"rows", json::array()}};
}

json chart(const std::string& id, const std::string& title, const std::string& kind, const std::string& x,
           const std::string& y) {
  return json{{"id", id}, {"title", title}, {"kind", kind}, {"x", x}, {"y", y}, {"data", json::array()}};
}

std::string isoTime(double t) {
  const std::time_t s = static_cast<std::time_t>(t);
  std::tm tm{};
  gmtime_r(&s, &tm);
  char b[40];
  std::strftime(b, sizeof b, "%Y-%m-%d %H:%M:%S UTC", &tm);
  return b;
}

std::string fixed(double v, int digits) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(pos);
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1.0 - f) + v[i + 1] * f : v[i];
}

// ---- the sweep --------------------------------------------------------------------------

json sweepSection(const store::Store& db, const store::SweepInfo& info, const std::vector<store::ResultTime>& times) {
  json s = section("sweep", "The sweep");
  const store::Progress p = db.progress();
  s["present"] = true;
  double cpu = 0.0;
  for (const store::ResultTime& r : times) cpu += r.seconds;
  s["text"].push_back("Cost " + info.cost + ", solver " + info.solver + ", " + std::to_string(p.points_total) +
                      " task points. " + (info.completed ? "The sweep has finished." : "The sweep is running."));
  json t = table("Tasks and results", {"what", "count"});
  const auto add = [&](const std::string& what, double v) { t["rows"].push_back(json::array({what, v})); };
  add("task points", p.points_total);
  add("optimize and refine tasks", p.tasks_total);
  add("done", p.tasks_done);
  add("failed", p.tasks_failed);
  add("pending or leased", p.tasks_pending + p.tasks_leased);
  add("results counted", p.results_total);
  add("results converged", p.results_converged);
  add("rollouts done", p.rollouts_done);
  add("rollouts walked", p.rollouts_walked);
  add("workers seen", p.workers_total);
  add("solver seconds (sum)", cpu);
  s["tables"].push_back(t);
  const std::vector<store::FailedTask> failed = db.failedTasks();
  if (!failed.empty()) {
    constexpr std::size_t kShown = 50;
    json f = table(std::to_string(failed.size()) + " tasks failed for good" +
                       (failed.size() > kShown ? " (the first " + std::to_string(kShown) + ")" : std::string()) +
                       ": gaitsweep retry puts them back",
                   {"task", "kind", "k_s", "k_t", "attempts", "reason"});
    for (std::size_t i = 0; i < std::min(kShown, failed.size()); ++i) {
      const store::FailedTask& x = failed[i];
      f["rows"].push_back(json::array({x.task_id, x.kind, x.ks, x.kt, x.attempts, x.reason}));
    }
    s["tables"].push_back(f);
  }
  s["pre"] = info.config_text;
  s["pre_title"] = "configuration (TOML)";
  return s;
}

/// A heat map over the task points: one cell per point, `value` its colour (NaN: grey).
json pointHeatmap(const std::string& id, const std::string& title, const std::string& value_title,
                  const std::vector<store::PointSummary>& points, double (*value)(const store::PointSummary&)) {
  json c = chart(id, title, "heatmap", "k_s (m)", "k_t (s)");
  c["value"] = value_title;
  for (const store::PointSummary& p : points) c["data"].push_back({{"x", p.ks}, {"y", p.kt}, {"v", num(value(p))}});
  return c;
}

json convergenceSection(const std::vector<store::PointSummary>& points) {
  json s = section("convergence", "Convergence per point");
  if (points.empty()) return absent(s, "The database has no task points yet.");
  s["present"] = true;
  json c = pointHeatmap("convergence", "Share of the starts that converged, per task point", "converged / starts",
                        points, [](const store::PointSummary& p) {
                          return p.starts > 0 ? std::min(1.0, static_cast<double>(p.converged) / p.starts)
                                              : std::nan("");
                        });
  c["domain"] = {0.0, 1.0};
  int converged_points = 0;
  for (const store::PointSummary& p : points) converged_points += p.converged > 0;
  s["text"].push_back(std::to_string(converged_points) + " of " + std::to_string(points.size()) +
                      " points have at least one converged result.");
  s["charts"].push_back(c);
  return s;
}

json solveTimeSection(const std::vector<store::ResultTime>& times) {
  json s = section("solve_time", "Time per solve");
  if (times.empty()) return absent(s, "No solver result has been stored yet.");
  s["present"] = true;
  json c = chart("solve_time", "Wall time per solve (every counted result)", "histogram", "seconds", "results");
  c["legend"] = "task";
  std::map<std::string, std::vector<double>> by;
  for (const store::ResultTime& r : times) {
    const std::string series = r.kind + (r.converged ? "" : " (not converged)");
    c["data"].push_back({{"v", r.seconds}, {"series", series}});
    by[series].push_back(r.seconds);
  }
  json t = table("Solve time by task kind", {"task", "results", "median s", "90 % s", "max s", "sum s"});
  for (const auto& [series, v] : by) {
    double sum = 0.0;
    for (double x : v) sum += x;
    t["rows"].push_back(json::array({series, static_cast<int>(v.size()), num(quantile(v, 0.5)),
                                     num(quantile(v, 0.9)), num(*std::max_element(v.begin(), v.end())), sum}));
  }
  s["tables"].push_back(t);
  s["charts"].push_back(c);
  return s;
}

json costSection(const std::vector<store::PointSummary>& points) {
  json s = section("cost_surface", "Cost surface");
  if (std::none_of(points.begin(), points.end(), [](const store::PointSummary& p) { return p.best_cost.has_value(); }))
    return absent(s, "No point has a converged result yet.");
  const json c = pointHeatmap("cost_surface", "Best cost per task point (grey: none converged)", "cost", points,
                              [](const store::PointSummary& p) { return p.best_cost.value_or(std::nan("")); });
  s["present"] = true;
  s["charts"].push_back(c);
  return s;
}

/// The adaptive rounds ([sweep.adaptive]): where the points came from, and how the held-out
/// violation of the rounds' model fell.
json adaptiveSection(const store::Store& db, const std::vector<store::PointSummary>& points) {
  json s = section("adaptive", "Adaptive sampling: the rounds");
  const std::vector<store::AdaptiveRoundRow> rounds = db.adaptiveRounds();
  if (rounds.empty()) return absent(s, "A uniform sweep: no adaptive round ([sweep.adaptive] rounds = 0).");
  s["present"] = true;
  int grid = 0, added = 0;
  for (const store::PointSummary& p : points) ++(p.origin == "adaptive" ? added : grid);
  const store::AdaptiveRoundRow& last = rounds.back();
  int planned = 0;
  for (const store::AdaptiveRoundRow& r : rounds) planned += r.points > 0;
  s["text"].push_back(std::to_string(grid) + " grid points and " + std::to_string(added) + " added by " +
                      std::to_string(planned) + " round(s) (criterion " + last.criterion + ", learner " + last.learner +
                      "). " +
                      (last.stop_reason.empty() ? std::string("More rounds may follow.")
                                                : "The rounds ended: " + last.stop_reason + "."));
  s["text"].push_back("Each round fits the learner on the points done so far and scores its predictions on the dense "
                      "time grid at seeded candidate points (the held-out set); the density study still uses the "
                      "grid's lines.");
  json t = table("Rounds", {"round", "training points", "held-out points", "held-out max violation",
                            "held-out median violation", "points added", "ended"});
  json c = chart("adaptive_violation", "Held-out dense violation of the rounds' model", "lines", "training points",
                 "dense violation");
  c["ylog"] = true;
  c["legend"] = "statistic";
  for (const store::AdaptiveRoundRow& r : rounds) {
    t["rows"].push_back(json::array({r.round, r.training_points, r.held_out_points,
                                     r.held_out_max_violation ? num(*r.held_out_max_violation) : json(nullptr),
                                     r.held_out_median_violation ? num(*r.held_out_median_violation) : json(nullptr),
                                     r.points, r.stop_reason}));
    if (r.held_out_max_violation)
      c["data"].push_back({{"x", r.training_points}, {"y", num(*r.held_out_max_violation)}, {"series", "max"}});
    if (r.held_out_median_violation)
      c["data"].push_back({{"x", r.training_points}, {"y", num(*r.held_out_median_violation)}, {"series", "median"}});
  }
  s["tables"].push_back(t);
  s["charts"].push_back(c);
  json m = chart("adaptive_points", "Task points by origin", "scatter", "k_s (m)", "k_t (s)");
  m["legend"] = "origin";
  m["scheme"] = "viridis";  // the grid first (darkest), then the rounds in order
  for (const store::PointSummary& p : points) {
    char label[32];
    std::snprintf(label, sizeof label, "round %02d", p.round);
    m["data"].push_back({{"x", p.ks}, {"y", p.kt}, {"c", p.origin == "adaptive" ? std::string(label) : "grid"}});
  }
  s["charts"].push_back(m);
  return s;
}

// ---- the learners -----------------------------------------------------------------------

const char* kLearnerOrder[] = {"knn", "tree", "poly", "epssvr", "nusvr", "gpr"};

std::vector<std::string> learnersIn(const std::vector<store::EvaluationRow>& rows, const std::string& study) {
  std::set<std::string> seen;
  for (const store::EvaluationRow& r : rows)
    if (r.study == study) seen.insert(r.learner);
  std::vector<std::string> out;
  for (const char* l : kLearnerOrder)
    if (seen.erase(l)) out.push_back(l);
  out.insert(out.end(), seen.begin(), seen.end());
  return out;
}

json tableOneSection(const std::vector<store::EvaluationRow>& rows) {
  json s = section("table1", "Table I: the best setting of each learner");
  json t = table("Grid search with cross-validation (MSE in p), then the selected setting scored by the NLP",
                 {"learner", "best setting", "CV MSE", "settings tried", "optimality loss", "max violation",
                  "max dense violation"});
  for (const std::string& l : learnersIn(rows, "grid_search")) {
    int tried = 0;
    const store::EvaluationRow* best = nullptr;
    const store::EvaluationRow* scored = nullptr;
    for (const store::EvaluationRow& r : rows) {
      if (r.learner != l) continue;
      if (r.study == "grid_search") {
        ++tried;
        if (r.selected) best = &r;
      }
      if (r.study == "cross_validation") scored = &r;
    }
    if (!best) continue;
    t["rows"].push_back(json::array({l, best->spec, num(best->mse), tried,
                                     scored ? num(scored->optimality_loss) : json(nullptr),
                                     scored ? num(scored->max_violation) : json(nullptr),
                                     scored ? num(scored->max_violation_dense) : json(nullptr)}));
  }
  if (t["rows"].empty()) return absent(s, "The learners have not been evaluated yet (gaitsweep evaluate).");
  s["present"] = true;
  s["tables"].push_back(t);
  json c = chart("table1_grid", "Every setting of the grid search: CV MSE by learner", "lines", "setting (grid order)",
                 "CV MSE");
  c["ylog"] = true;
  c["legend"] = "learner";
  std::map<std::string, int> index;
  for (const store::EvaluationRow& r : rows)
    if (r.study == "grid_search" && std::isfinite(r.mse) && r.mse > 0)
      c["data"].push_back({{"x", index[r.learner]++}, {"y", r.mse}, {"series", r.learner}});
  s["charts"].push_back(c);
  return s;
}

json tableTwoSection(const std::vector<store::EvaluationRow>& rows) {
  json s = section("table2", "Table II: prediction time against training-set size");
  std::set<int> sizes;
  std::map<std::string, std::map<int, double>> by;
  for (const store::EvaluationRow& r : rows)
    if (r.study == "runtime" && std::isfinite(r.predict_seconds)) {
      sizes.insert(r.train_samples);
      by[r.learner][r.train_samples] = r.predict_seconds;
    }
  if (by.empty()) return absent(s, "No runtime study is stored (gaitsweep evaluate measures it).");
  s["present"] = true;
  std::vector<std::string> columns{"learner"};
  for (auto it = sizes.rbegin(); it != sizes.rend(); ++it) columns.push_back(std::to_string(*it) + " samples, µs");
  json t = table("Mean time of one single-point prediction", columns);
  json c = chart("table2_runtime", "Prediction time against training-set size", "lines", "training samples",
                 "µs per prediction");
  c["ylog"] = true;
  c["legend"] = "learner";
  for (const std::string& l : learnersIn(rows, "runtime")) {
    json row = json::array({l});
    for (auto it = sizes.rbegin(); it != sizes.rend(); ++it) {
      const auto f = by[l].find(*it);
      row.push_back(f == by[l].end() ? json(nullptr) : num(f->second * 1e6));
      if (f != by[l].end()) c["data"].push_back({{"x", *it}, {"y", f->second * 1e6}, {"series", l}});
    }
    t["rows"].push_back(row);
  }
  s["tables"].push_back(t);
  s["charts"].push_back(c);
  return s;
}

json densitySection(const std::vector<store::EvaluationRow>& rows) {
  json s = section("density", "Figs. 4 and 5: sampling density");
  struct Metric {
    const char* id;
    const char* title;
    double store::EvaluationRow::*field;
    bool log;
  };
  const Metric metrics[] = {{"mse", "MSE in p", &store::EvaluationRow::mse, true},
                            {"loss", "optimality loss", &store::EvaluationRow::optimality_loss, false},
                            {"violation", "max constraint violation", &store::EvaluationRow::max_violation, true}};
  bool any = false;
  for (const auto& [axis, fig] : {std::pair<const char*, const char*>{"ks", "4"}, {"kt", "5"}})
    for (const Metric& m : metrics) {
      json c = chart(std::string("fig") + fig + "_" + m.id,
                     std::string("Fig. ") + fig + ": " + m.title + " against the samples kept along " +
                         (std::string(axis) == "ks" ? "k_s" : "k_t"),
                     "lines", "training samples", m.title);
      c["ylog"] = m.log;
      c["legend"] = "learner";
      for (const store::EvaluationRow& r : rows) {
        const double v = r.*m.field;
        if (r.study != "density" || r.axis != axis || !std::isfinite(v) || (m.log && v <= 0)) continue;
        c["data"].push_back({{"x", r.train_samples}, {"y", v}, {"series", r.learner}});
      }
      if (c["data"].empty()) continue;
      any = true;
      s["charts"].push_back(c);
    }
  if (!any) return absent(s, "No sampling-density study is stored (gaitsweep evaluate runs it).");
  s["present"] = true;
  s["text"].push_back(
      "Each learner's selected setting, trained on every n-th grid line along one axis and tested on the "
      "same held-out points: the error in p, the optimality loss (relative cost above the optimum after "
      "scoring the prediction in the NLP) and the worst constraint violation.");
  return s;
}

json parametersSection(const store::Store& db, const std::vector<store::EvaluationRow>& rows, const CollectOptions& o) {
  json s = section("parameters", "Fig. 3: spline parameters over the task space");
  if (!o.models) return absent(s, "Not drawn in this view (it retrains the learners).");
  std::vector<std::string> learners = learnersIn(rows, "grid_search");
  if (learners.empty()) return absent(s, "The learners have not been evaluated yet, so there is nothing to retrain.");
  const config::Definition def = pipeline::sweepDefinition(db);
  const pipeline::Dataset data = pipeline::loadDataset(db, def);
  const spline::CyclicSubspace& cyclic = def.setup->cyclic;
  // The parameters that vary most over the task space.
  const Eigen::VectorXd spread = (data.P.rowwise() - data.P.colwise().mean()).colwise().norm();
  std::vector<int> order(static_cast<std::size_t>(spread.size()));
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return spread[a] > spread[b]; });
  order.resize(std::min<std::size_t>(order.size(), static_cast<std::size_t>(std::max(1, o.fig3_parameters))));
  // The grid lines through the middle of the task space.
  std::vector<double> ks_values, kt_values;
  for (int i = 0; i < data.size(); ++i) {
    ks_values.push_back(data.K(i, 0));
    kt_values.push_back(data.K(i, 1));
  }
  const auto middle = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
    return v[v.size() / 2];
  };
  const double kt_mid = middle(kt_values), ks_mid = middle(ks_values);
  const auto [ks_lo, ks_hi] = std::minmax_element(ks_values.begin(), ks_values.end());
  const auto [kt_lo, kt_hi] = std::minmax_element(kt_values.begin(), kt_values.end());
  struct Line {
    int axis;
    double fixed, lo, hi;
  };
  const Line lines[] = {{0, kt_mid, *ks_lo, *ks_hi}, {1, ks_mid, *kt_lo, *kt_hi}};
  std::vector<json> charts;
  for (const Line& line : lines)
    for (int p : order) {
      json c = chart("fig3_p" + std::to_string(p) + (line.axis == 0 ? "_ks" : "_kt"),
                     "p[" + std::to_string(p) + "] along " + (line.axis == 0 ? "k_s at k_t = " : "k_t at k_s = ") +
                         fixed(line.fixed, 3) + (line.axis == 0 ? " s" : " m"),
                     "lines", line.axis == 0 ? "k_s (m)" : "k_t (s)", "p[" + std::to_string(p) + "] (rad)");
      c["legend"] = "";
      c["markers"] = {"optimal"};
      c["points"] = false;
      for (int i = 0; i < data.size(); ++i)
        if (std::abs(data.K(i, 1 - line.axis) - line.fixed) < 1e-9)
          c["data"].push_back({{"x", data.K(i, line.axis)}, {"y", data.P(i, p)}, {"series", "optimal"}});
      charts.push_back(c);
    }
  std::vector<std::string> trained;
  for (const std::string& l : learners) {
    const std::optional<learn::LearnerSpec> spec = pipeline::selectedSpec(rows, l);
    if (!spec) continue;
    const pipeline::TrainedModel t = pipeline::train(data, def, *spec, std::nan(""));
    trained.push_back(l);
    Eigen::VectorXd x(t.learner->outputs());
    std::size_t ci = 0;
    for (const Line& line : lines) {
      constexpr int kSamples = 61;
      std::vector<Eigen::VectorXd> ps;
      for (int j = 0; j < kSamples; ++j) {
        const double v = line.lo + (line.hi - line.lo) * j / (kSamples - 1);
        const Eigen::Vector2d k = line.axis == 0 ? Eigen::Vector2d(v, line.fixed) : Eigen::Vector2d(line.fixed, v);
        t.learner->predict(k, x);
        ps.push_back(cyclic.toP(x.head(data.nz)));
      }
      for (int p : order) {
        json& c = charts[ci++];
        for (int j = 0; j < kSamples; ++j)
          c["data"].push_back({{"x", line.lo + (line.hi - line.lo) * j / (kSamples - 1)},
                               {"y", ps[static_cast<std::size_t>(j)][p]}, {"series", l}});
      }
    }
  }
  if (trained.empty()) return absent(s, "No learner's selected setting could be rebuilt from the evaluation table.");
  s["present"] = true;
  s["text"].push_back("The " + std::to_string(order.size()) +
                      " spline parameters that vary most over the training set, along the grid lines through "
                      "the middle of the task space: the optima (points) and each learner's selected setting, "
                      "retrained on the whole training set (lines).");
  for (json& c : charts) s["charts"].push_back(c);
  return s;
}

json branchesSection(const std::vector<store::DatasetRow>& rows, const std::vector<store::EvaluationRow>& evals) {
  json s = section("branches", "Fig. 6: the branches found by curation");
  if (rows.empty()) return absent(s, "Curation has not run yet (gaitsweep evaluate runs it first).");
  s["present"] = true;
  json c = chart("fig6_branches", "The training set's branches over the task space", "scatter", "k_s (m)", "k_t (s)");
  c["legend"] = "branch";
  json cost = chart("fig6_cost", "Cost of the chosen result along k_s, by branch", "scatter", "k_s (m)", "cost");
  cost["legend"] = "branch";
  cost["pointSize"] = 30;
  std::map<std::string, int> counts;
  std::map<std::string, int> reasons;
  for (const store::DatasetRow& r : rows) {
    const std::string b = r.kept ? "branch " + std::to_string(r.branch) : "dropped";
    c["data"].push_back({{"x", r.ks}, {"y", r.kt}, {"c", b}});
    cost["data"].push_back({{"x", r.ks}, {"y", num(r.cost)}, {"c", b}});
    ++counts[b];
    ++reasons[r.reason];
  }
  json t = table("Points per branch", {"branch", "points"});
  for (const auto& [b, n] : counts) t["rows"].push_back(json::array({b, n}));
  s["tables"].push_back(t);
  json why = table("Why each point's result was chosen", {"reason", "points"});
  for (const auto& [r, n] : reasons) why["rows"].push_back(json::array({r, n}));
  s["tables"].push_back(why);
  for (const store::EvaluationRow& e : evals)
    if (e.study == "curation")
      s["text"].push_back("kNN cross-validated MSE " + e.spec + ": " + fixed(e.mse * 1e6, 2) + "e-6 (" +
                          std::to_string(e.train_samples) + " points)");
  s["charts"].push_back(c);
  s["charts"].push_back(cost);
  return s;
}

json rolloutsSection(const store::Store& db) {
  json s = section("rollouts", "Rollouts in Simbody");
  const std::vector<store::RolloutRow> rows = db.rollouts();
  if (rows.empty()) return absent(s, "No rollout has been stored yet (gaitsweep validate).");
  s["present"] = true;
  json t = table("Success rate per source", {"source", "learner", "settings", "rollouts", "walked", "rate"});
  for (const store::RolloutSummaryRow& r : db.rolloutSummary())
    t["rows"].push_back(json::array({r.source, r.learner, r.settings_hash, r.rollouts, r.walked, r.success_rate}));
  s["tables"].push_back(t);
  std::map<std::string, int> causes;
  for (const std::string source : {"optimal", "predicted"}) {
    json c = chart("rollouts_" + source,
                   source == "optimal" ? "Optimal gaits: verdict per task point"
                                       : "Predicted gaits (every learner): verdict per task point",
                   "scatter", "k_s (m)", "k_t (s)");
    c["legend"] = "verdict";
    c["pointSize"] = source == "optimal" ? 60 : 30;
    for (const store::RolloutRow& r : rows) {
      if (r.source != source) continue;
      const std::string verdict =
          r.outcome.walked ? "walked" : (r.outcome.fell_at_s ? "fell (" : "off (") + r.outcome.cause + ")";
      c["data"].push_back({{"x", r.ks}, {"y", r.kt}, {"c", verdict}});
      ++causes[source + ": " + verdict];
    }
    if (!c["data"].empty()) s["charts"].push_back(c);
  }
  json v = table("Verdicts", {"verdict", "rollouts"});
  for (const auto& [k, n] : causes) v["rows"].push_back(json::array({k, n}));
  s["tables"].push_back(v);
  return s;
}

json zmpSection(const store::Store& db) {
  json s = section("zmp_tracking", "Fig. 7: centre of pressure against the planned ZMP");
  const std::vector<store::RolloutLogRow> logs = db.rolloutLogs();
  if (logs.empty())
    return absent(s, "The database holds no rollout log (the validation keeps the logs of a few representative "
                     "rollouts: gaitsweep validate).");
  s["present"] = true;
  json t = table("Logged rollouts", {"rollout", "source", "learner", "k_s (m)", "k_t (s)", "verdict", "rows"});
  for (const store::RolloutLogRow& l : logs) {
    const std::string who = l.source == "optimal" ? "optimal gait" : l.learner + " prediction";
    json c = chart("fig7_r" + std::to_string(l.rollout_id),
                   "Rollout " + std::to_string(l.rollout_id) + ": " + who + " at k_s = " + fixed(l.ks, 3) +
                       " m, k_t = " + fixed(l.kt, 3) + " s (" + (l.walked ? "walked" : "did not walk: " + l.cause) + ")",
                   "lines", "t (s)", "x relative to the stance foot (m)");
    c["points"] = false;
    c["legend"] = "";
    c["dashed"] = {"heel edge", "toe edge"};
    c["colors"] = {{"planned ZMP", "#d62728"}, {"CoP (Simbody)", "#1f77b4"}, {"heel edge", "#555555"},
                   {"toe edge", "#999999"}};
    c["width"] = 860;
    c["height"] = 240;
    const std::size_t rows = l.data.size() / 3;
    for (std::size_t i = 0; i < rows; ++i) {
      const double time = l.data[3 * i];
      c["data"].push_back({{"x", time}, {"y", num(l.data[3 * i + 1])}, {"series", "planned ZMP"}});
      c["data"].push_back({{"x", time}, {"y", num(l.data[3 * i + 2])}, {"series", "CoP (Simbody)"}});
    }
    if (rows > 0) {
      const double t0 = l.data.front(), t1 = l.data[3 * (rows - 1)];
      for (const auto& [edge, x] : {std::pair<const char*, double>{"heel edge", l.sole_heel_x}, {"toe edge", l.sole_toe_x}}) {
        c["data"].push_back({{"x", t0}, {"y", x}, {"series", edge}});
        c["data"].push_back({{"x", t1}, {"y", x}, {"series", edge}});
      }
    }
    s["charts"].push_back(c);
    t["rows"].push_back(json::array({l.rollout_id, l.source, l.learner, l.ks, l.kt,
                                     l.walked ? "walked" : "off: " + l.cause, static_cast<int>(rows)}));
  }
  s["tables"].push_back(t);
  s["text"].push_back("The planned ZMP (from the plan's contact wrenches) and the centre of pressure Simbody "
                      "measured, both relative to the stance foot, with the sole's edges: the ZMP criterion "
                      "holds while both stay between them.");
  return s;
}

}  // namespace

const std::vector<std::string>& sectionNames() {
  static const std::vector<std::string> names{"sweep",    "convergence", "solve_time", "cost_surface",
                                              "adaptive", "table1",      "table2",     "density",
                                              "parameters", "branches",  "rollouts",   "zmp_tracking"};
  return names;
}

json collect(const store::Store& db, const CollectOptions& options) {
  const std::optional<store::SweepInfo> info = db.sweep();
  if (!info) throw std::invalid_argument("database '" + db.path() + "' holds no sweep yet");
  const std::vector<store::PointSummary> points = db.pointSummaries();
  const std::vector<store::EvaluationRow> evals = db.evaluations();
  json report;
  report["title"] = "gaitsweep report";
  report["subtitle"] = db.path() + " · " + info->cost + " cost · generated " + isoTime(store::now());
  report["database"] = db.path();
  json sections = json::array();
  const std::vector<store::ResultTime> times = db.resultTimes();
  sections.push_back(sweepSection(db, *info, times));
  sections.push_back(convergenceSection(points));
  sections.push_back(solveTimeSection(times));
  sections.push_back(costSection(points));
  sections.push_back(adaptiveSection(db, points));
  sections.push_back(tableOneSection(evals));
  sections.push_back(tableTwoSection(evals));
  sections.push_back(densitySection(evals));
  sections.push_back(parametersSection(db, evals, options));
  sections.push_back(branchesSection(db.dataset(), evals));
  sections.push_back(rolloutsSection(db));
  sections.push_back(zmpSection(db));
  report["sections"] = sections;
  return report;
}

}  // namespace gaitsweep::report
