// `gaitsweep rollout`: one gait (the database's optimum at a grid point, or a model's
// prediction) walked in Simbody, with the verdict and its metrics.

#include <cstdio>
#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "gaitsweep/config/config.hpp"
#include "gaitsweep/gait/task.hpp"
#include "gaitsweep/pipeline/pipeline.hpp"
#include "gaitsweep/coordinator/local_sweep.hpp"
#include "gaitsweep/pipeline/rollout.hpp"
#include "gaitsweep/pipeline/validate.hpp"
#include "progress.hpp"
#include "validators.hpp"

namespace gaitsweep::cli {

nlohmann::json rolloutMetricsJson(const sim::RolloutResult& r) {
  const sim::RolloutMetrics& m = r.metrics;
  return {{"walked", r.walked},
          {"fell", r.fell},
          {"fell_at_s", r.fell ? nlohmann::json(r.fell_at_s) : nlohmann::json()},
          {"cause", r.cause == sim::Cause::kNone ? nlohmann::json() : nlohmann::json(sim::causeName(r.cause))},
          {"steps", r.steps},
          {"simulated_s", r.simulated_s},
          {"seconds", r.seconds},
          {"max_base_x_error", m.max_base_x_error},
          {"max_base_height_error", m.max_base_height_error},
          {"max_pitch_error", m.max_pitch_error},
          {"max_slip", m.max_slip},
          {"max_touchdown_error", m.max_touchdown_error},
          {"cop_rms", m.cop_rms},
          {"cop_max", m.cop_max},
          {"max_torque_ratio", m.max_torque_ratio},
          {"saturated_fraction", m.saturated_fraction},
          {"realtime_factor", m.realtime_factor},
          {"integrator_steps", r.integrator_steps},
          {"dynamics_evaluations", r.dynamics_evaluations}};
}

void printRolloutText(const sim::RolloutResult& r) {
  const sim::RolloutMetrics& m = r.metrics;
  if (r.walked)
    std::printf("walked %d steps (%.2f s simulated)\n", r.steps, r.simulated_s);
  else if (r.fell)
    std::printf("fell at %.3f s (%s) of %d steps\n", r.fell_at_s, sim::causeName(r.cause), r.steps);
  else
    std::printf("did not walk: %s beyond its threshold over %d steps\n", sim::causeName(r.cause), r.steps);
  std::printf("  base error  x %.4f m  height %.4f m  pitch %.4f rad\n", m.max_base_x_error, m.max_base_height_error,
              m.max_pitch_error);
  std::printf("  stance slip %.4f m  touchdown error %.4f m\n", m.max_slip, m.max_touchdown_error);
  std::printf("  CoP vs planned ZMP  rms %.4f m  max %.4f m\n", m.cop_rms, m.cop_max);
  std::printf("  max |tau|/effort %.3f  saturated %.2f %%\n", m.max_torque_ratio, 100.0 * m.saturated_fraction);
  std::printf("  %.2f s wall, %.2fx real time (%.2f integrator steps and %.1f dynamics evaluations per ms)\n", r.seconds,
              m.realtime_factor, r.simulated_s > 0.0 ? r.integrator_steps / (1e3 * r.simulated_s) : 0.0,
              r.simulated_s > 0.0 ? r.dynamics_evaluations / (1e3 * r.simulated_s) : 0.0);
}

namespace {


struct RolloutArgs {
  std::string db, model, config, log;
  double ks = 0.0, kt = 0.0;
  int steps = 0;
  bool strict = false, json = false;
};

/// The gait to walk, its sweep's definition and cost: from the database or the model.
struct Source {
  config::Definition def;
  std::string cost;
  pipeline::GaitToWalk gait;
};

Source gaitSource(const RolloutArgs& a) {
  Source s;
  if (!a.db.empty()) {
    const store::Store db(a.db, store::Access::kRead);
    s.def = pipeline::sweepDefinition(db);
    s.cost = gait::costName(s.def.config.sweep.cost);
    s.gait = pipeline::optimalGait(db, a.ks, a.kt);
    return s;
  }
  const learn::Predictor predictor = loadPredictor(a.model);
  const learn::ModelInfo& info = predictor.info();
  s.def = config::fromTexts(info.config_text, info.urdf_text, "the model's config");
  s.cost = info.cost;
  s.gait = pipeline::predictedGait(predictor, a.ks, a.kt, a.strict);
  if (!s.gait.note.empty()) std::fprintf(stderr, "gaitsweep: warning: %s; extrapolating\n", s.gait.note.c_str());
  return s;
}

void runRollout(const RolloutArgs& a) {
  if (a.db.empty() == a.model.empty()) throw UsageError("rollout: give exactly one of --db and --model");
  const Source s = gaitSource(a);
  sim::RolloutOptions options = a.config.empty() ? s.def.config.rollout : config::loadConfig(a.config).rollout;
  if (a.steps > 0) options.steps = a.steps;
  if (!a.log.empty() && !std::ofstream(a.log)) throw UsageError("--log: cannot write '" + a.log + "'");
  const sim::RolloutResult r = pipeline::walkGait(s.def, gait::parseCost(s.cost), s.gait, options, !a.log.empty());
  if (!a.log.empty()) {
    std::ofstream out(a.log);
    sim::writeRolloutLog(out, s.def.setup->model, r.log);
    if (!out) throw UsageError("--log: cannot write '" + a.log + "'");
  }
  const pipeline::GaitToWalk& g = s.gait;
  if (a.json) {
    nlohmann::json j = {{"ks", g.ks}, {"kt", g.kt}, {"source", g.source}, {"cost", s.cost},
                        {"settings_hash", config::rolloutSettingsHash(options)}};
    if (g.point_id) j["point_id"] = *g.point_id;
    if (g.source == "predicted") j.update({{"learner", g.learner}, {"spec", g.spec}});
    j.update(rolloutMetricsJson(r));
    if (!a.log.empty()) j["log"] = a.log;
    std::cout << j.dump() << "\n";
  } else {
    std::printf("%s gait at ks %.4g m, kt %.4g s (%s cost%s%s)\n", g.source.c_str(), g.ks, g.kt, s.cost.c_str(),
                g.spec.empty() ? "" : ", ", g.spec.c_str());
    printRolloutText(r);
  }
  if (!r.walked) throw ExitCode{3};
}

void addRolloutCommand(CLI::App& app) {
  auto a = std::make_shared<RolloutArgs>();
  CLI::App* cmd = app.add_subcommand(
      "rollout", "Walk one gait in Simbody: the database's optimum at a grid point, or a model's prediction");
  auto* db = cmd->add_option("--db", a->db, "Sweep database: walk its best result at the grid point (ks, kt)")
                 ->check(CLI::ExistingFile);
  auto* model = cmd->add_option("--model", a->model, "Model file: walk its prediction at (ks, kt)")
                    ->check(CLI::ExistingFile);
  db->excludes(model);
  cmd->add_option("--ks", a->ks, "Stride length k_s, m")->required()->check(finiteIn(gait::kKsMin, gait::kKsMax, "m"));
  cmd->add_option("--kt", a->kt, "Step time k_t, s")->required()->check(finiteIn(gait::kKtMin, gait::kKtMax, "s"));
  cmd->add_option("--steps", a->steps, "Steps to walk (default: [rollout] steps)")->check(CLI::Range(1, 1000));
  cmd->add_option("--config", a->config,
                  "Take the [rollout] settings from this config (default: those of the database or model)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--log", a->log, "Write the per-millisecond log (planned and simulated q, tau, CoP, forces) as CSV");
  cmd->add_flag("--strict", a->strict, "With --model: refuse a point outside the trained range (exit 2)");
  cmd->add_flag("--json", a->json, "Print one JSON object");
  cmd->callback([a] { runRollout(*a); });
}

}  // namespace

nlohmann::json rolloutSummaryJson(const store::Store& db, const std::string& settings_hash) {
  nlohmann::json rows = nlohmann::json::array();
  for (const store::RolloutSummaryRow& r : db.rolloutSummary())
    if (settings_hash.empty() || r.settings_hash == settings_hash)
      rows.push_back({{"source", r.source}, {"learner", r.learner.empty() ? nlohmann::json() : nlohmann::json(r.learner)},
                      {"rollouts", r.rollouts}, {"walked", r.walked}, {"success_rate", r.success_rate},
                      {"settings_hash", r.settings_hash}});
  return rows;
}

void printRolloutSummary(const nlohmann::json& rows) {
  std::printf("%-10s %-8s %9s %7s %8s\n", "source", "learner", "rollouts", "walked", "success");
  for (const nlohmann::json& r : rows)
    std::printf("%-10s %-8s %9d %7d %7.1f%%\n", r["source"].get<std::string>().c_str(),
                r["learner"].is_null() ? "-" : r["learner"].get<std::string>().c_str(), r["rollouts"].get<int>(),
                r["walked"].get<int>(), 100.0 * r["success_rate"].get<double>());
}

namespace {

struct ValidateArgs {
  std::string db, config;
  int steps = 0, workers = 2, off_grid = -1;
  bool json = false, optimal_only = false;
};

void printValidation(const ValidateArgs& a, coordinator::Outcome outcome, const pipeline::ValidationPlan& plan,
                     const store::Progress& p, const nlohmann::json& summary) {
  if (!a.json) {
    std::printf("validation %s: %d rollouts done, %d failed (settings %s)\n", coordinator::outcomeName(outcome),
                p.rollouts_done, p.rollouts_failed, plan.settings_hash.c_str());
    printRolloutSummary(summary);
    return;
  }
  std::cout << nlohmann::json{{"db", a.db},
                              {"outcome", coordinator::outcomeName(outcome)},
                              {"settings_hash", plan.settings_hash},
                              {"planned", {{"optimal", plan.optimal}, {"cross_validation", plan.cross_validation},
                                           {"off_grid", plan.off_grid}, {"added", plan.added}}},
                              {"rollouts_total", p.rollouts_total},
                              {"rollouts_done", p.rollouts_done},
                              {"rollouts_failed", p.rollouts_failed},
                              {"rollouts_walked", p.rollouts_walked},
                              {"summary", summary}}
                   .dump()
            << "\n";
}

void runValidate(const ValidateArgs& a) {
  store::Store db(a.db);
  const store::Progress before = db.progress();
  if (before.tasks_pending + before.tasks_leased > 0)
    throw UsageError("validate: the sweep in '" + a.db + "' has not finished (" +
                     std::to_string(before.tasks_pending + before.tasks_leased) +
                     " tasks pending or leased); resume it with `gaitsweep run` or a coordinator first");
  const config::Definition def = pipeline::sweepDefinition(db);
  if (def.config.sweep.solver == "synthetic")
    throw UsageError("validate: the sweep in '" + a.db + "' ran the synthetic solver; its results are not gaits");
  config::Config cfg = def.config;
  if (!a.config.empty()) {
    const config::Config other = config::loadConfig(a.config);
    cfg.rollout = other.rollout;
    cfg.validation = other.validation;
  }
  if (a.steps > 0) cfg.rollout.steps = a.steps;
  pipeline::ValidationOptions v;
  v.off_grid_points = a.off_grid >= 0 ? a.off_grid : cfg.validation.off_grid_points;
  v.seed = cfg.validation.seed;
  v.predicted = cfg.validation.predicted && !a.optimal_only;
  const pipeline::Log log = [&](const std::string& line) {
    if (!a.json) std::printf("%s\n", line.c_str());
  };
  const pipeline::ValidationPlan plan = pipeline::planValidation(db, cfg.rollout, v, log);
  coordinator::LocalSweepOptions local;
  local.workers = a.workers;
  local.urdf_text = def.urdf_text;
  Progress bar("validate");
  const coordinator::Outcome outcome =
      coordinator::runLocalSweep(db, cfg, local, stopFlag(), [&](const store::Progress& p) {
        if (!a.json) bar.update(p.rollouts_done + p.rollouts_failed, p.rollouts_total);
      });
  printValidation(a, outcome, plan, db.progress(), rolloutSummaryJson(db, plan.settings_hash));
  if (const int code = outcomeCode(outcome, a.db)) throw ExitCode{code};
}

void addValidateCommand(CLI::App& app) {
  auto a = std::make_shared<ValidateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "validate",
      "Walk a finished sweep's gaits in Simbody with local workers: every grid point's optimum, each learner's "
      "cross-validation predictions and the model's at seeded off-grid points (table rollout; resumable)");
  cmd->add_option("--db", a->db, "Sweep database (finished)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--steps", a->steps, "Steps per rollout (default: [rollout] steps)")->check(CLI::Range(1, 1000));
  cmd->add_option("--workers", a->workers, "Local worker processes")->capture_default_str()->check(CLI::Range(1, 256));
  cmd->add_option("--config", a->config,
                  "Take the [rollout] and [validation] settings from this config (default: the database's)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--off-grid", a->off_grid,
                  "Rollouts of the final model at seeded points off the grid (default: [validation] off_grid_points)")
      ->check(CLI::Range(0, 100000));
  cmd->add_flag("--optimal-only", a->optimal_only, "Only the optimal gaits (no predictions)");
  cmd->add_flag("--json", a->json, "Print one JSON object");
  cmd->callback([a] { runValidate(*a); });
}

}  // namespace

void addSimCommands(CLI::App& app) {
  addRolloutCommand(app);
  addValidateCommand(app);
}

}  // namespace gaitsweep::cli
