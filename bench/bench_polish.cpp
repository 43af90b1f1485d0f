// Polish benchmark: seeded off-grid task points inside a model's trained range, each
// answered these ways side by side in one run, on one core:
//   predict  the plain prediction (scored on the dense grid; time of the prediction alone),
//   polish   the prediction polished (gaitsweep::polish with --method, the model's
//            collocation, then rounds),
//   baseline the same polish another way (--baseline): by Ipopt alone (ipopt, the default,
//            unless --method ipopt), or without the training sample's active set
//            (no-active-set), or none,
//   nominal  one solve from the nominal start (noise 0), as a sweep's start would be,
//   full     the multi-start solve of a sweep point (--starts seeds, the best refined).
// For each: the fraction within the dense bound, median and p90 time, and the cost against
// the full solve and against the cheapest any of them found at the point. Release:
//   taskset -c 1 build/bench/gaitsweep-polish-bench --model FILE [--points 200] [--seed 1]
//       [--starts 4] [--no-full] [--no-nominal] [--method auto|sqp|ipopt] [--baseline ipopt|no-active-set|none]
//       [--tol T] [--mu-init M] [--bound-push B] [--sqp-stationarity S] [--sqp-cost-change C] [--sqp-cost-rise R] [--json]
// (--tol, --mu-init, --bound-push, --sqp-stationarity, --sqp-cost-change, --sqp-cost-rise: the polish's PolishOptions, to study
// them side by side).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <numeric>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "gaitsweep/config/setup.hpp"
#include "gaitsweep/gait/problem.hpp"
#include "gaitsweep/gait/solver.hpp"
#include "gaitsweep/learn/model_file.hpp"
#include "gaitsweep/polish/polish.hpp"
#include "guarded_main.hpp"

using namespace gaitsweep;
using Clock = std::chrono::steady_clock;

namespace {

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(pos), hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

struct Method {
  explicit Method(std::string n) : name(std::move(n)) {}
  std::string name;
  std::vector<double> seconds, cost, dense, iterations;
  std::vector<bool> feasible;
  void add(double s, double c, double d, double it, bool ok) {
    seconds.push_back(s);
    cost.push_back(c);
    dense.push_back(d);
    iterations.push_back(it);
    feasible.push_back(ok);
  }
};

int usage(const char* argv0) {
  std::fprintf(stderr,
               "usage: %s --model FILE [--points N] [--seed S] [--starts N] [--no-full] [--no-nominal] [--method auto|sqp|ipopt] "
               "[--baseline ipopt|no-active-set|none] [--tol T] [--mu-init M] [--bound-push B] [--sqp-stationarity S] [--sqp-cost-change C] [--sqp-cost-rise R] [--json]\n",
               argv0);
  return 2;
}

}  // namespace

int run(int argc, char** argv) {
  std::string model_path;
  int points = 200, starts = 4;
  std::uint64_t seed = 1;
  bool full = true, json = false, with_nominal = true;
  polish::PolishOptions options;
  std::string baseline = "ipopt";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has = i + 1 < argc;
    if (a == "--model" && has) model_path = argv[++i];
    else if (a == "--points" && has) points = std::atoi(argv[++i]);
    else if (a == "--seed" && has) seed = std::strtoull(argv[++i], nullptr, 10);
    else if (a == "--starts" && has) starts = std::atoi(argv[++i]);
    else if (a == "--no-full") full = false;
    else if (a == "--no-nominal") with_nominal = false;
    else if (a == "--tol" && has) options.tol = std::atof(argv[++i]);
    else if (a == "--mu-init" && has) options.mu_init = std::atof(argv[++i]);
    else if (a == "--bound-push" && has) options.bound_push = std::atof(argv[++i]);
    else if (a == "--sqp-stationarity" && has) options.sqp_stationarity = std::atof(argv[++i]);
    else if (a == "--sqp-cost-change" && has) options.sqp_cost_change = std::atof(argv[++i]);
    else if (a == "--sqp-cost-rise" && has) options.sqp_cost_rise = std::atof(argv[++i]);
    else if (a == "--method" && has) options.method = polish::parseMethod(argv[++i]);
    else if (a == "--baseline" && has) baseline = argv[++i];
    else if (a == "--json") json = true;
    else return usage(argv[0]);
  }
  if (model_path.empty() || points < 1 || starts < 1 ||
      (baseline != "ipopt" && baseline != "no-active-set" && baseline != "none"))
    return usage(argv[0]);
  const learn::Predictor pred = learn::Predictor::load(model_path);
  const learn::ModelInfo& info = pred.info();
  const config::Definition def = config::fromTexts(info.config_text, info.urdf_text, "the model's config");
  const config::Setup& setup = *def.setup;
  const gait::ProblemOptions& po = def.config.problem;
  const gait::Cost cost = gait::parseCost(info.cost);
  const polish::Polisher polisher(pred, options);
  // The same polish another way, side by side: by Ipopt alone (unless that is the method
  // measured), or without the training sample's active set.
  polish::PolishOptions baseline_options = options;
  if (baseline == "ipopt") baseline_options.method = polish::PolishMethod::kIpopt;
  else baseline_options.sample_active_set = false;
  const polish::Polisher baseline_polisher(pred, baseline_options);
  const bool compare = baseline == "no-active-set" || (baseline == "ipopt" && options.method != polish::PolishMethod::kIpopt);

  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ks(info.ks_min, info.ks_max), kt(info.kt_min, info.kt_max);
  Method predict("predict"), polished("polish"), by_baseline(baseline), nominal("nominal"), multi("full");
  nlohmann::json runs = nlohmann::json::array();
  int by_sqp = 0;  // polishes the SQP finished
  std::fprintf(stderr, "%s: %s (%s cost), %d points, seed %llu%s\n", model_path.c_str(), info.spec.c_str(),
               info.cost.c_str(), points, static_cast<unsigned long long>(seed), full ? "" : ", no full solves");
  for (int i = 0; i < points; ++i) {
    const Eigen::Vector2d k(ks(rng), kt(rng));
    const gait::GaitProblem uniform(setup.model, setup.trajectory, setup.cyclic, po, {k[0], k[1]}, cost);
    // The plain prediction: timed alone, then scored.
    Eigen::VectorXd x(pred.outputs());
    const auto t0 = Clock::now();
    pred.predict(k, x);
    const double predict_s = std::chrono::duration<double>(Clock::now() - t0).count();
    const gait::Score ps = gait::score(uniform, x);
    predict.add(predict_s, ps.cost, ps.max_violation_dense, 0, ps.max_violation_dense <= po.dense_tol);
    // The polish.
    const polish::PolishResult pr = polisher.polish(k, x);
    polished.add(pr.polish_seconds, pr.cost, pr.max_violation_dense, pr.polish_iterations, pr.success);
    if (pr.method == "sqp") ++by_sqp;
    polish::PolishResult ir;
    if (compare) {
      ir = baseline_polisher.polish(k, x);
      by_baseline.add(ir.polish_seconds, ir.cost, ir.max_violation_dense, ir.polish_iterations, ir.success);
    }
    // One solve from the nominal start.
    gait::StartOptions start = def.config.start;
    start.noise = 0.0;
    const auto t1 = Clock::now();
    const gait::SolveResult nr = with_nominal ? gait::solve(uniform, start, 0) : gait::SolveResult{};
    const double nominal_s = std::chrono::duration<double>(Clock::now() - t1).count();
    if (with_nominal)
      nominal.add(nominal_s, nr.score.cost, nr.score.max_violation_dense, nr.iterations, nr.converged());
    nlohmann::json run = {{"ks", k[0]},
                          {"kt", k[1]},
                          {"predict_cost", ps.cost},
                          {"predict_dense", ps.max_violation_dense},
                          {"polish_status", pr.status},
                          {"polish_cost", pr.cost},
                          {"polish_dense", pr.max_violation_dense},
                          {"polish_seconds", pr.polish_seconds},
                          {"polish_iterations", pr.polish_iterations},
                          {"polish_method", pr.method},
                          {"polish_refinements", pr.refinements},
                          {"sqp_stop", pr.sqp_stop},
                          {"baseline_seconds", ir.polish_seconds},
                          {"baseline_cost", ir.cost},
                          {"baseline_iterations", ir.polish_iterations},
                          {"baseline_refinements", ir.refinements},
                          {"nominal_status", gait::statusName(nr.status)},
                          {"nominal_cost", nr.score.cost},
                          {"nominal_seconds", nominal_s}};
    if (full) {
      const polish::PolishResult fr = polisher.solve(k, starts);
      multi.add(fr.polish_seconds, fr.cost, fr.max_violation_dense, fr.polish_iterations, fr.success);
      run["full_status"] = fr.status;
      run["full_cost"] = fr.cost;
      run["full_seconds"] = fr.polish_seconds;
    }
    runs.push_back(run);
    std::fprintf(stderr, "%3d ks %.3f kt %.3f  predict dense %.3g  polish %s%s%s %s %.3f s %d it cost %.6g  nominal %.3f s%s\n", i,
                 k[0], k[1], ps.max_violation_dense, pr.method.c_str(), pr.sqp_stop.empty() ? "" : " after sqp ",
                 pr.sqp_stop.c_str(), pr.status.c_str(), pr.polish_seconds, pr.polish_iterations, pr.cost,
                 nominal_s,
                 full ? (" full " + std::to_string(multi.seconds.back()) + " s cost " + std::to_string(multi.cost.back())).c_str()
                      : "");
  }
  // The cheapest dense-feasible cost any method found at each point: with a cost of many local
  // minima the full solve's starts miss some too, so each method is also told against this.
  std::vector<double> cheapest(static_cast<std::size_t>(points), std::numeric_limits<double>::infinity());
  for (const Method* m : {&predict, &polished, &by_baseline, &nominal, &multi})
    for (std::size_t i = 0; i < m->cost.size() && i < cheapest.size(); ++i)
      if (m->feasible[i]) cheapest[i] = std::min(cheapest[i], m->cost[i]);
  nlohmann::json summary = nlohmann::json::array();
  std::printf("polish method %s: the SQP finished %d of %d polishes\n", polish::methodName(options.method), by_sqp,
              points);
  for (Method* m : {&predict, &polished, &by_baseline, &nominal, &multi}) {
    if (m->seconds.empty()) continue;
    const int ok = static_cast<int>(std::count(m->feasible.begin(), m->feasible.end(), true));
    std::vector<double> rel;  // cost against the full solve, where both are dense-feasible
    if (full)
      for (std::size_t i = 0; i < m->cost.size(); ++i)
        if (m->feasible[i] && multi.feasible[i]) rel.push_back(m->cost[i] / multi.cost[i] - 1.0);
    std::vector<double> abs_rel(rel.size());
    std::transform(rel.begin(), rel.end(), abs_rel.begin(), [](double r) { return std::abs(r); });
    const int within = static_cast<int>(std::count_if(rel.begin(), rel.end(), [](double r) { return r <= 0.005; }));
    std::vector<double> rel_cheapest;  // against the cheapest any method found, where dense-feasible
    for (std::size_t i = 0; i < m->cost.size(); ++i)
      if (m->feasible[i] && std::isfinite(cheapest[i])) rel_cheapest.push_back(m->cost[i] / cheapest[i] - 1.0);
    const int within_cheapest = static_cast<int>(
        std::count_if(rel_cheapest.begin(), rel_cheapest.end(), [](double r) { return r <= 0.005; }));
    summary.push_back({{"method", m->name},
                       {"points", m->seconds.size()},
                       {"dense_feasible", ok},
                       {"seconds_median", percentile(m->seconds, 0.5)},
                       {"seconds_mean", std::accumulate(m->seconds.begin(), m->seconds.end(), 0.0) / static_cast<double>(m->seconds.size())},
                       {"seconds_p90", percentile(m->seconds, 0.9)},
                       {"iterations_median", percentile(m->iterations, 0.5)},
                       {"dense_median", percentile(m->dense, 0.5)},
                       {"cost_vs_full_median", percentile(rel, 0.5)},
                       {"cost_vs_full_abs_p90", percentile(abs_rel, 0.9)},
                       {"cost_within_0.5pct_of_full", within},
                       {"cost_compared", rel.size()},
                       {"cost_vs_cheapest_median", percentile(rel_cheapest, 0.5)},
                       {"cost_within_0.5pct_of_cheapest", within_cheapest}});
    std::printf("%-8s %d/%zu dense-feasible; time median %.4g s, p90 %.4g s, mean %.4g s; iterations median %.0f; "
                "cost vs full median %+.3f %%, |.| p90 %.3f %%, within 0.5 %%: %d of %zu; "
                "within 0.5 %% of the cheapest found: %d\n",
                m->name.c_str(), ok, m->seconds.size(), percentile(m->seconds, 0.5), percentile(m->seconds, 0.9),
                std::accumulate(m->seconds.begin(), m->seconds.end(), 0.0) / static_cast<double>(m->seconds.size()),
                percentile(m->iterations, 0.5), 100 * percentile(rel, 0.5), 100 * percentile(abs_rel, 0.9), within,
                rel.size(), within_cheapest);
  }
  if (json)
    std::cout << nlohmann::json{{"model", model_path}, {"baseline", compare ? baseline : "none"}, {"summary", summary}, {"runs", runs}}.dump()
              << "\n";
  return 0;
}

int main(int argc, char** argv) { return gaitsweep::bench::guardedMain(argc, argv, run); }
