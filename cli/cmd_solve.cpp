// `gaitsweep solve`: one optimal cyclic step for a task point, from one seeded start.

#include <cstdio>
#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "gaitsweep/gait/task.hpp"
#include "validators.hpp"
#include "gaitsweep/config/config.hpp"
#include "gaitsweep/config/setup.hpp"
#include "gaitsweep/gait/solver.hpp"
#include "gaitsweep/gait/trajectory.hpp"
#include "gaitsweep/model/model.hpp"

namespace gaitsweep::cli {
namespace {

nlohmann::json resultJson(const gait::SolveResult& r, const gait::GaitProblem& problem,
                          const std::string& stage) {
  nlohmann::json j{{"stage", stage},
                   {"status", gait::statusName(r.status)},
                   {"cost", r.score.cost},
                   {"max_violation", r.score.max_violation},
                   {"max_violation_dense", r.score.max_violation_dense},
                   {"worst_constraint", r.score.worst.worst_block},
                   {"worst_constraint_t", r.score.worst.worst_t},
                   {"iterations", r.iterations},
                   {"seconds", r.seconds},
                   {"refinements", r.refinements},
                   {"collocation", r.collocation},
                   {"ks", problem.task().ks_m},
                   {"kt", problem.task().kt_s},
                   {"cost_function", gait::costName(problem.cost())},
                   {"split", gait::splitName(problem.options().split)}};
  j["p"] = std::vector<double>(r.p.data(), r.p.data() + r.p.size());
  j["z"] = std::vector<double>(r.z.data(), r.z.data() + r.z.size());
  j["w"] = std::vector<double>(r.w.data(), r.w.data() + r.w.size());
  return j;
}

void printResult(const gait::SolveResult& r, const std::string& stage) {
  std::printf("%-7s %-12s cost %.6g  max_violation %.3g (dense %.3g, %s at t = %.3f s)  "
              "%d iterations  %.3f s  %d refinement(s), %zu added knot(s)\n",
              stage.c_str(), gait::statusName(r.status), r.score.cost, r.score.max_violation,
              r.score.max_violation_dense,
              r.score.worst.worst_block.empty() ? "-" : r.score.worst.worst_block.c_str(),
              r.score.worst.worst_t, r.iterations, r.seconds, r.refinements, r.collocation.size());
}

/// One solve (and, asked, its refine), printed or as JSON; exit 3 when it did not converge.
template <class Args>
void solveCommand(const Args& a) {
  const gait::Cost cost = gait::parseCost(a.cost);
  const config::Config cfg = config::loadConfig(a.config);
  const std::unique_ptr<const config::Setup> setup = config::makeSetup(cfg);
  const gait::GaitProblem problem(setup->model, setup->trajectory, setup->cyclic, cfg.problem, {a.ks, a.kt}, cost);
  gait::SolveResult result = gait::solve(problem, cfg.start, a.seed);
  nlohmann::json out = resultJson(result, problem, "solve");
  if (!a.json) printResult(result, "solve");
  if (a.refine) {
    const gait::SolveResult refined = gait::refine(problem, result.x, result.collocation);
    if (!a.json) printResult(refined, "refine");
    nlohmann::json r = resultJson(refined, problem, "refine");
    r["solve"] = out;
    for (const char* key : {"p", "z", "w"}) r["solve"].erase(key);
    out = r;
    result = refined;
  }
  out["seed"] = a.seed;
  if (!a.trajectory.empty()) problem.writeTrajectory(a.trajectory, result.x, a.dt);
  if (a.json) std::cout << out.dump() << "\n";
  if (!result.converged()) throw ExitCode{3};
}

}  // namespace

void addSolveCommand(CLI::App& app) {
  struct Args {
    double ks = 0.6, kt = 0.8;
    std::string cost = "velocity";
    std::uint64_t seed = 1;
    std::string config = dataFile("configs/default.toml");
    std::string trajectory;
    bool refine = false, json = false;
    double dt = 0.001;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "solve", "Solve the gait NLP for one task point from one seeded start (Ipopt)");
  cmd->add_option("--ks", args->ks, "Stride length k_s, m")
      ->capture_default_str()
      ->check(finiteIn(gait::kKsMin, gait::kKsMax, "m"));
  cmd->add_option("--kt", args->kt, "Step time k_t, s")
      ->capture_default_str()
      ->check(finiteIn(gait::kKtMin, gait::kKtMax, "s"));
  cmd->add_option("--cost", args->cost, "Cost: velocity or torque")->capture_default_str();
  cmd->add_option("--seed", args->seed, "Seed of the random start")
      ->capture_default_str()
      ->check(wholeIn(UINT64_MAX));
  cmd->add_option("--config", args->config, "Config file ([problem] and [start] tables)")
      ->capture_default_str()
      ->check(CLI::ExistingFile);
  cmd->add_flag("--refine", args->refine, "Re-solve the result with refine_tol");
  cmd->add_flag("--json", args->json, "Print one JSON object");
  cmd->add_option("--trajectory", args->trajectory, "Write the trajectory as CSV to this file");
  cmd->add_option("--dt", args->dt, "Time step of the trajectory CSV, s")
      ->capture_default_str()
      ->check(finiteIn(1e-5, 0.1, "s"));
  cmd->callback([args] { solveCommand(*args); });
}

}  // namespace gaitsweep::cli
