// Solve benchmark: a fixed set of 20 (k, seed) pairs across the paper's task range, for one
// cost. Prints every solve and the summary: convergence rate, median and 90th-percentile
// wall time, iterations. Build Release and pin one core:
//   taskset -c 1 build/bench/gaitsweep-solve-bench --cost velocity [--config FILE] [--json]

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <string>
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

}  // namespace

int main(int argc, char** argv) {
  std::string cost_name = "velocity", config_path = GAITSWEEP_SOURCE_DIR "/configs/default.toml";
  bool json = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--cost") && i + 1 < argc) cost_name = argv[++i];
    else if (!std::strcmp(argv[i], "--config") && i + 1 < argc) config_path = argv[++i];
    else if (!std::strcmp(argv[i], "--json")) json = true;
    else {
      std::fprintf(stderr, "usage: %s [--cost velocity|torque] [--config FILE] [--json]\n", argv[0]);
      return 2;
    }
  }
  const gait::Cost cost = gait::parseCost(cost_name);
  const config::Config cfg = config::loadConfig(config_path);
  const std::unique_ptr<const config::Setup> setup = config::makeSetup(cfg);

  const double ks[] = {0.0, 0.3, 0.6, 0.9, 1.2};
  const double kt[] = {0.5, 0.7, 0.9, 1.08};
  std::vector<double> seconds, iterations;
  int success = 0, acceptable = 0, total = 0;
  nlohmann::json runs = nlohmann::json::array();
  for (int a = 0; a < 5; ++a)
    for (int b = 0; b < 4; ++b) {
      const std::uint64_t seed = 1 + (a * 4 + b) % 3;
      const gait::GaitProblem problem(setup->model, setup->trajectory, setup->cyclic, cfg.problem, {ks[a], kt[b]}, cost);
      const gait::SolveResult r = gait::solve(problem, cfg.start, seed);
      ++total;
      success += r.status == gait::SolveStatus::kSuccess;
      acceptable += r.status == gait::SolveStatus::kAcceptable;
      seconds.push_back(r.seconds);
      iterations.push_back(r.iterations);
      runs.push_back({{"ks", ks[a]}, {"kt", kt[b]}, {"seed", seed}, {"status", gait::statusName(r.status)},
                      {"cost", r.score.cost}, {"max_violation", r.score.max_violation},
                      {"max_violation_dense", r.score.max_violation_dense},
                      {"iterations", r.iterations}, {"seconds", r.seconds}});
      if (!json)
        std::printf("ks %.2f kt %.2f seed %llu  %-14s cost %-10.5g viol %.1e dense %.1e  %4d it  %.3f s\n",
                    ks[a], kt[b], static_cast<unsigned long long>(seed), gait::statusName(r.status),
                    r.score.cost, r.score.max_violation, r.score.max_violation_dense, r.iterations,
                    r.seconds);
    }
  const nlohmann::json summary{{"cost", cost_name},
                               {"solves", total},
                               {"success", success},
                               {"acceptable", acceptable},
                               {"success_rate", double(success) / total},
                               {"converged_rate", double(success + acceptable) / total},
                               {"median_seconds", percentile(seconds, 0.5)},
                               {"p90_seconds", percentile(seconds, 0.9)},
                               {"median_iterations", percentile(iterations, 0.5)},
                               {"p90_iterations", percentile(iterations, 0.9)}};
  if (json) {
    std::cout << nlohmann::json{{"summary", summary}, {"runs", runs}}.dump(2) << "\n";
  } else {
    std::printf("%s: %d/%d success, %d acceptable; wall time median %.3f s, p90 %.3f s; "
                "iterations median %.0f, p90 %.0f\n",
                cost_name.c_str(), success, total, acceptable, percentile(seconds, 0.5),
                percentile(seconds, 0.9), percentile(iterations, 0.5), percentile(iterations, 0.9));
  }
  return 0;
}
