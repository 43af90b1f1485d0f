// Solve benchmark: a fixed set of 20 (k, seed) pairs across the paper's task range, for one
// cost. Prints every solve and the summary: convergence rate, median and 90th-percentile
// wall time, iterations, dense violation, refinement rounds. Every pair is solved twice, side
// by side in one run: "uniform" on the collocation alone (dense_tol = inf, as before adaptive
// collocation), then "config" as configured (default dense_tol = 1e-3, 3 rounds; --dense-tol X
// and --max-refinements N override them). With --compare-mumps both are also solved with
// linear_solver = "mumps", pair by pair, against the configured solver (default condensed);
// with --compare-fresh-hessian with hessian_reuse = 0 (the Hessian's differences taken at
// every iterate) against the configured reuse.
// Release, one core:
//   taskset -c 1 build/bench/gaitsweep-solve-bench --cost velocity [--config FILE] [--json]
//       [--dense-tol 1e-3 [--max-refinements 3]] [--compare-mumps] [--compare-fresh-hessian]

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <iostream>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "gaitsweep/config/config.hpp"
#include "gaitsweep/config/setup.hpp"
#include "gaitsweep/gait/solver.hpp"

using namespace gaitsweep;

namespace {

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(pos);
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - lo) * (v[hi] - v[lo]);
}


struct Variant {
  Variant(std::string n, const gait::ProblemOptions& o) : name(std::move(n)), options(o) {}
  std::string name;
  gait::ProblemOptions options;
  std::vector<double> seconds, iterations, dense, refinements;
  int success = 0, acceptable = 0, dense_infeasible = 0, total = 0;
  nlohmann::json runs = nlohmann::json::array();

  void add(double ks, double kt, std::uint64_t seed, const gait::SolveResult& r, bool print) {
    ++total;
    success += r.status == gait::SolveStatus::kSuccess;
    acceptable += r.status == gait::SolveStatus::kAcceptable;
    dense_infeasible += r.status == gait::SolveStatus::kDenseInfeasible;
    seconds.push_back(r.seconds);
    iterations.push_back(r.iterations);
    dense.push_back(r.score.max_violation_dense);
    refinements.push_back(r.refinements);
    runs.push_back({{"variant", name}, {"ks", ks}, {"kt", kt}, {"seed", seed}, {"status", gait::statusName(r.status)},
                    {"cost", r.score.cost}, {"max_violation", r.score.max_violation},
                    {"max_violation_dense", r.score.max_violation_dense}, {"worst_constraint", r.score.worst.worst_block},
                    {"refinements", r.refinements}, {"iterations", r.iterations}, {"hessians", r.hessians},
                    {"hessian_differences", r.hessian_differences}, {"seconds", r.seconds}});
    if (print)
      std::printf("%-17s ks %.2f kt %.2f seed %llu  %-16s cost %-10.5g viol %.1e dense %.1e (%s)  %d ref  %4d it  %.3f s\n",
                  name.c_str(), ks, kt, static_cast<unsigned long long>(seed), gait::statusName(r.status),
                  r.score.cost, r.score.max_violation, r.score.max_violation_dense,
                  r.score.worst.worst_block.c_str(), r.refinements, r.iterations, r.seconds);
  }

  nlohmann::json summary(const std::string& cost_name) const {
    return {{"variant", name},
            {"cost", cost_name},
            {"solves", total},
            {"success", success},
            {"acceptable", acceptable},
            {"dense_infeasible", dense_infeasible},
            {"success_rate", double(success) / total},
            {"converged_rate", double(success + acceptable) / total},
            {"median_seconds", percentile(seconds, 0.5)},
            {"p90_seconds", percentile(seconds, 0.9)},
            {"median_iterations", percentile(iterations, 0.5)},
            {"p90_iterations", percentile(iterations, 0.9)},
            {"median_dense", percentile(dense, 0.5)},
            {"max_dense", percentile(dense, 1.0)},
            {"median_refinements", percentile(refinements, 0.5)}};
  }
};

}  // namespace

int main(int argc, char** argv) {
  std::string cost_name = "velocity", config_path = GAITSWEEP_SOURCE_DIR "/configs/default.toml";
  bool json = false, compare_mumps = false, compare_fresh = false;
  double dense_tol = -1.0;
  int max_refinements = -1;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--cost") && i + 1 < argc) cost_name = argv[++i];
    else if (!std::strcmp(argv[i], "--config") && i + 1 < argc) config_path = argv[++i];
    else if (!std::strcmp(argv[i], "--dense-tol") && i + 1 < argc) dense_tol = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--max-refinements") && i + 1 < argc) max_refinements = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--json")) json = true;
    else if (!std::strcmp(argv[i], "--compare-mumps")) compare_mumps = true;
    else if (!std::strcmp(argv[i], "--compare-fresh-hessian")) compare_fresh = true;
    else {
      std::fprintf(stderr, "usage: %s [--cost velocity|torque] [--config FILE] [--json] [--dense-tol X "
                           "[--max-refinements N]] [--compare-mumps] [--compare-fresh-hessian]\n", argv[0]);
      return 2;
    }
  }
  const gait::Cost cost = gait::parseCost(cost_name);
  const config::Config cfg = config::loadConfig(config_path);
  const std::unique_ptr<const config::Setup> setup = config::makeSetup(cfg);
  std::vector<Variant> variants{Variant("uniform", cfg.problem), Variant("config", cfg.problem)};
  variants[0].options.dense_tol = std::numeric_limits<double>::infinity();
  if (dense_tol > 0.0) variants[1].options.dense_tol = dense_tol;
  if (max_refinements >= 0) variants[1].options.max_refinements = max_refinements;
  // Each variant again with one option changed, solved pair by pair beside it.
  const auto compare = [&variants](const std::string& mine, const std::string& theirs,
                                   const std::function<void(gait::ProblemOptions&)>& change) {
    const std::size_t count = variants.size();
    for (std::size_t v = 0; v < count; ++v) {
      Variant other = variants[v];
      other.name += "/" + theirs;
      change(other.options);
      variants[v].name += "/" + mine;
      variants.push_back(std::move(other));
    }
  };
  if (compare_mumps)
    compare(gait::linearSolverName(cfg.problem.linear_solver), "mumps",
            [](gait::ProblemOptions& o) { o.linear_solver = gait::LinearSolver::kMumps; });
  if (compare_fresh)
    compare("reuse", "fresh", [](gait::ProblemOptions& o) { o.hessian_reuse = 0.0; });
  const double ks[] = {0.0, 0.3, 0.6, 0.9, 1.2};
  const double kt[] = {0.5, 0.7, 0.9, 1.08};
  for (int a = 0; a < 5; ++a)
    for (int b = 0; b < 4; ++b) {
      const std::uint64_t seed = 1 + (a * 4 + b) % 3;
      for (Variant& v : variants) {
        const gait::GaitProblem problem(setup->model, setup->trajectory, setup->cyclic, v.options, {ks[a], kt[b]}, cost);
        v.add(ks[a], kt[b], seed, gait::solve(problem, cfg.start, seed), !json);
      }
    }
  nlohmann::json summaries = nlohmann::json::array(), runs = nlohmann::json::array();
  for (const Variant& v : variants) {
    summaries.push_back(v.summary(cost_name));
    for (const auto& r : v.runs) runs.push_back(r);
  }
  if (json) {
    std::cout << nlohmann::json{{"summary", summaries}, {"runs", runs}}.dump(2) << "\n";
    return 0;
  }
  for (const Variant& v : variants)
    std::printf("%s %s: %d/%d success, %d acceptable, %d dense_infeasible; wall time median %.3f s, p90 %.3f s; "
                "iterations median %.0f, p90 %.0f; dense violation median %.2g, max %.2g; refinements median %.0f\n",
                cost_name.c_str(), v.name.c_str(), v.success, v.total, v.acceptable, v.dense_infeasible,
                percentile(v.seconds, 0.5), percentile(v.seconds, 0.9), percentile(v.iterations, 0.5),
                percentile(v.iterations, 0.9), percentile(v.dense, 0.5), percentile(v.dense, 1.0),
                percentile(v.refinements, 0.5));
  return 0;
}
