// `gaitsweep scan`: the nominal scan (nominal step per grid point, fitted, sampled with
// inverse dynamics, summarized), and `gaitsweep run`: the main job, the sweep with an
// embedded coordinator and local workers.

#include <cstdio>
#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "gaitsweep/config/config.hpp"
#include "gaitsweep/config/setup.hpp"
#include "gaitsweep/coordinator/stages.hpp"
#include "gaitsweep/store/store.hpp"
#include "gaitsweep/gait/nominal_scan.hpp"
#include "gaitsweep/model/model.hpp"
#include "progress.hpp"
#include "validators.hpp"

namespace gaitsweep::cli {
namespace {

nlohmann::json toJson(const gait::ScanRow& r) {
  nlohmann::json j{{"ks", r.task.ks_m}, {"kt", r.task.kt_s}, {"ok", r.ok}};
  if (!r.ok) {
    j["error"] = r.error;
    return j;
  }
  const gait::TrajectorySummary& s = r.summary;
  j.update({{"fit_rms_rad", r.fit_rms},
            {"cyclic_error", r.cyclic_error},
            {"max_torque_ratio", s.max_torque_ratio},
            {"max_velocity_ratio", s.max_velocity_ratio},
            {"max_position_excess_rad", s.max_position_excess},
            {"min_normal_force_N", s.min_normal_force},
            {"min_zmp_margin_m", s.min_zmp_margin},
            {"max_friction_ratio", s.max_friction_ratio},
            {"min_swing_clearance_m", s.min_swing_clearance},
            {"max_placement_error_m", s.max_placement_error}});
  return j;
}

/// The sweep with a progress bar, the best table, then the learning stages.
template <class Args>
void runMainJob(Args& run) {
  const config::Config cfg = config::loadConfig(run.config);
  store::Store db(run.db);
  if (!run.json)
    std::printf("\nsweep: %s cost, %d start(s) per point, %s solver, %d local worker(s), database %s\n",
                gait::costName(cfg.sweep.cost), cfg.sweep.starts_per_point, cfg.sweep.solver.c_str(),
                run.local.workers, run.db.c_str());
  Progress bar("sweep");
  const int expected = cfg.grid.ks.points * cfg.grid.kt.points * (cfg.sweep.starts_per_point + 1);
  coordinator::StageOptions stages = run.stages;
  stages.learn = !run.no_learn;
  stages.validate = !run.no_validate;
  stages.report = !run.no_report;
  coordinator::LocalSweepOptions local = run.local;
  bool sweep_printed = false;
  const auto printSweep = [&] {  // once the sweep has finished, before the learning stages' lines
    if (sweep_printed || run.json) return;
    sweep_printed = true;
    const store::Progress p = db.progress();
    std::printf("sweep %s: %d tasks done, %d failed, %d results (%d converged)\n",
                p.tasks_pending + p.tasks_leased == 0 ? (p.tasks_failed ? "incomplete" : "complete") : "stopped",
                p.tasks_done, p.tasks_failed, p.results_total, p.results_converged);
    printBest(db.bestPerPoint(), false, false);
    if (stages.learn) std::printf("\nlearning: curation, evaluation and the best learner (%s)\n", run.db.c_str());
  };
  Progress learning_bar("learning");
  stages.log = [&](const std::string& line) {
    // The adaptive and seeding rounds belong to the sweep: before its summary.
    if (line.rfind("adaptive", 0) == 0 || line.rfind("seeding", 0) == 0) {
      if (!run.json) std::printf("\n%s\n", line.c_str()), std::fflush(stdout);
      return;
    }
    printSweep();
    if (!run.json && run.verbose) std::printf("%s\n", line.c_str()), std::fflush(stdout);
  };
  stages.learning.progress = [&](int done, int total) {
    printSweep();
    if (!run.json && !run.verbose) learning_bar.update(done, total);
  };
  Progress validation_bar("validate");
  bool learning_printed = false;
  const auto printLearned = [&](const std::optional<pipeline::LearningReport>& learning) {
    if (learning_printed || run.json) return;
    learning_printed = true;
    if (learning) printLearning(*learning, stages.learning.model_path, false);
  };
  const coordinator::StageReport r =
      coordinator::runLocalStages(db, cfg, local, stages, stopFlag(), [&](const store::Progress& p) {
        if (run.json) return;
        if (p.rollouts_total > 0 && p.tasks_pending + p.tasks_leased == 0)
          validation_bar.update(p.rollouts_done + p.rollouts_failed, p.rollouts_total);
        else
          bar.update(p.tasks_done + p.tasks_failed, std::max(expected, p.tasks_total));
      });
  printSweep();
  printLearned(r.learning);
  if (r.validation && !run.json) {
    const store::Progress p = db.progress();
    std::printf("\nvalidation %s: %d rollouts done, %d failed (Simbody, %d steps each, settings %s)\n",
                coordinator::outcomeName(r.validated), p.rollouts_done, p.rollouts_failed, cfg.rollout.steps,
                r.validation->settings_hash.c_str());
    printRolloutSummary(rolloutSummaryJson(db, r.validation->settings_hash));
  }
  if (!run.json) {
    if (r.report)
      std::printf("\nreport: %s (%zu figure files)\n", r.report->index.c_str(), r.report->figures.size());
    else if (stages.report && r.overall() != coordinator::Outcome::kStopped)
      std::fprintf(stderr, "gaitsweep: warning: report not written: %s\n", r.not_reported.c_str());
  }
  if (run.json) printBest(db.bestPerPoint(), true, false);
  if (const int code = outcomeCode(r.overall(), run.db)) throw ExitCode{code};
}

}  // namespace

void addRunCommand(CLI::App& app) {
  struct RunArgs {
    std::string config = dataFile("configs/default.toml"), db = "gaitsweep.db";
    coordinator::LocalSweepOptions local;
    coordinator::StageOptions stages;
    bool json = false, no_learn = false, no_validate = false, no_report = false, verbose = false;
  };
  auto run = std::make_shared<RunArgs>();
  run->stages.learning.model_path = "gaitsweep.model";
  CLI::App* rcmd = app.add_subcommand(
      "run", "The main job: the sweep of a config with an embedded coordinator and local worker processes "
             "(seeded starts per grid point, each point's best refined, every result stored in --db; resumes an "
             "interrupted sweep), its best table, then curation, evaluation and the best learner's model");
  rcmd->add_option("--config", run->config, "Config file")->capture_default_str()->check(CLI::ExistingFile);
  rcmd->add_option("--db", run->db, "Sweep database (created, or resumed when it exists)")->capture_default_str();
  rcmd->add_option("--workers", run->local.workers, "Local worker processes")
      ->capture_default_str()
      ->check(CLI::Range(1, 256));
  rcmd->add_option("--prefetch", run->local.prefetch, "Tasks each worker holds at once (for very short tasks)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
  rcmd->add_flag("--json", run->json, "Print the best result per point as a JSON list");
  rcmd->add_option("--model", run->stages.learning.model_path, "Where the best learner's model file goes")
      ->capture_default_str();
  rcmd->add_flag("--no-learn", run->no_learn, "Stop after the sweep (no curation, evaluation or training)");
  addSelectOption(*rcmd, run->stages.learning.select);
  rcmd->add_flag("--no-validate", run->no_validate, "Skip the validation (Simbody rollouts of the gaits)");
  rcmd->add_flag("--no-report", run->no_report, "Do not write the report (<db>.report/) at the end");
  rcmd->add_flag("--verbose", run->verbose,
                 "Print every line of the learning stages (each setting's CV MSE; they are also in the database)");
  rcmd->callback([run] { runMainJob(*run); });
}

namespace {

void writeScanCsv(const std::string& path, const nlohmann::json& all) {
  std::ofstream csv(path);
  if (!csv) throw std::invalid_argument("--out: cannot write '" + path + "'");
  const char* keys[] = {"ks", "kt", "ok", "fit_rms_rad", "cyclic_error", "max_torque_ratio",
                        "max_velocity_ratio", "max_position_excess_rad", "min_normal_force_N", "min_zmp_margin_m",
                        "max_friction_ratio", "min_swing_clearance_m", "max_placement_error_m"};
  for (std::size_t i = 0; i < std::size(keys); ++i) csv << (i ? "," : "") << keys[i];
  csv << "\n";
  for (const nlohmann::json& r : all) {
    for (std::size_t i = 0; i < std::size(keys); ++i)
      csv << (i ? "," : "") << (r.contains(keys[i]) ? r[keys[i]].dump() : "");
    csv << "\n";
  }
}

/// The scan as a table; returns how many nominal steps are within the limits.
int printScanTable(const std::vector<gait::ScanRow>& rows) {
  std::printf("%6s %6s %9s %7s %7s %8s %8s %7s %8s  %s\n", "ks_m", "kt_s", "fit_rad", "tau/max", "qd/max", "minFz_N",
              "zmp_m", "|Fx/Fz|", "clear_m", "within limits");
  int within = 0;
  for (const gait::ScanRow& r : rows) {
    if (!r.ok) {
      std::printf("%6.3f %6.3f  %s\n", r.task.ks_m, r.task.kt_s, r.error.c_str());
      continue;
    }
    const gait::TrajectorySummary& s = r.summary;
    const bool ok = s.max_torque_ratio <= 1 && s.max_velocity_ratio <= 1 && s.max_position_excess <= 0 &&
                    s.min_normal_force > 0 && s.min_zmp_margin >= 0;
    within += ok;
    std::printf("%6.3f %6.3f %9.2e %7.3f %7.3f %8.1f %8.4f %7.3f %8.4f  %s\n", r.task.ks_m, r.task.kt_s, r.fit_rms,
                s.max_torque_ratio, s.max_velocity_ratio, s.min_normal_force, s.min_zmp_margin,
                s.max_friction_ratio, s.min_swing_clearance, ok ? "yes" : "no");
  }
  return within;
}

}  // namespace

void addScanCommand(CLI::App& app) {
  struct Args {
    std::string config = dataFile("configs/default.toml"), out;
    double dt = 0.001;
    bool json = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "scan", "The nominal scan: for every grid point the kinematic nominal step (the "
              "optimizer's seed) fitted by the spline and evaluated with inverse dynamics");
  cmd->add_option("--config", args->config, "Config file")->capture_default_str()->check(CLI::ExistingFile);
  cmd->add_option("--out", args->out, "Write the scan as CSV to this file");
  cmd->add_option("--dt", args->dt, "Sampling step of the dense evaluation, s")
      ->capture_default_str()
      ->check(finiteIn(1e-5, 0.1, "s"));
  cmd->add_flag("--json", args->json, "Print the scan as a JSON array");
  cmd->callback([args] {
    const config::Config cfg = config::loadConfig(args->config);
    const std::unique_ptr<const config::Setup> setup = config::makeSetup(cfg);
    const model::Model& m = setup->model;
    if (!args->json)
      std::printf("gaitsweep scan: robot '%s' (%.1f kg), spline %d x %d (N_SPLINE %d, N_CYCLIC %d), grid %d x %d, "
                  "r_p %.2f\n",
                  m.name.c_str(), m.total_mass, model::kNumJoints, cfg.spline.control_points,
                  setup->trajectory.numParams(), setup->cyclic.dimension(), cfg.grid.ks.points, cfg.grid.kt.points,
                  cfg.problem.single_support_ratio);
    Progress progress("nominal scan");
    const std::vector<gait::ScanRow> rows = gait::scanNominal(
        m, setup->trajectory, setup->cyclic, cfg.grid.ks.values(), cfg.grid.kt.values(),
        cfg.problem.single_support_ratio, cfg.start, args->dt, [&](int done, int total) { progress.update(done, total); });
    nlohmann::json all = nlohmann::json::array();
    for (const gait::ScanRow& r : rows) all.push_back(toJson(r));
    if (!args->out.empty()) writeScanCsv(args->out, all);
    if (args->json) {
      std::cout << all.dump(2) << "\n";
      return;
    }
    const int within = printScanTable(rows);
    std::printf("%d of %zu nominal steps are within the torque, velocity, position, contact and ZMP limits%s\n",
                within, rows.size(), args->out.empty() ? "" : (", scan written to " + args->out).c_str());
  });
}

}  // namespace gaitsweep::cli
