// `gaitsweep walk`: a sequence of steps planned from a model (predicted, optionally polished,
// the switches blended or optimized) and walked in Simbody, with the verdict per step; its
// log, plot and animation.

#include <cstdio>
#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "gaitsweep/config/config.hpp"
#include "gaitsweep/figures/walk_figures.hpp"
#include "gaitsweep/pipeline/walk.hpp"
#include "validators.hpp"

namespace gaitsweep::cli {

namespace {

constexpr std::size_t kMaxSteps = 1000;

struct WalkArgs {
  std::string model, sequence, from_file, config, log, animate, plot;
  bool json = false, no_blend = false, fallback = false, no_second_try = false;
  std::string polish_method = "auto";
  CLI::Option* sequence_option = nullptr;
  pipeline::WalkOptions o;
};

nlohmann::json stepJson(int n, const sim::StepReport& s, const plan::WalkStep& planned,
                        const std::optional<polish::PolishResult>& polished,
                        const std::optional<polish::PolishResult>& transition) {
  nlohmann::json j = {{"step", n},
                      {"ks", s.task.ks_m},
                      {"kt", s.task.kt_s},
                      {"blended", s.blended},
                      {"optimized", planned.optimized},
                      {"reached", s.reached},
                      {"walked", s.walked},
                      {"fell", s.fell},
                      {"cause", s.cause == sim::Cause::kNone ? nlohmann::json() : nlohmann::json(sim::causeName(s.cause))},
                      {"max_pitch_error", s.max_pitch_error},
                      {"max_base_height_error", s.max_base_height_error},
                      {"max_slip", s.max_slip},
                      {"touchdown_error", s.touchdown_seen ? nlohmann::json(s.touchdown_error) : nlohmann::json()},
                      {"cop_rms", s.cop_rms},
                      {"max_torque_ratio", s.max_torque_ratio},
                      {"planned_zmp_excess_m", planned.zmp_excess_m},
                      {"planned_zmp_outside", planned.zmp_outside}};
  if (polished) {
    j["polished"] = polished->success;
    j["polish_status"] = polished->status;
    j["polish_method"] = polished->fell_back ? "full_solve" : polished->method;
    j["polish_seconds"] = polished->polish_seconds;
  }
  if (transition) {
    j["transition_status"] = transition->status;
    j["transition_seconds"] = transition->polish_seconds;
    j["transition_iterations"] = transition->polish_iterations;
    j["transition_cost"] = transition->cost;
    j["transition_max_violation_dense"] = transition->max_violation_dense;
    j["transition_worst_constraint"] = transition->worst_constraint;
    j["transition_worst_constraint_t"] = transition->worst_constraint_t;
  }
  return j;
}

const char* verdictOf(const sim::StepReport& s) {
  if (!s.reached) return "-";
  if (s.fell) return "FELL";
  return s.walked ? "walked" : "off";
}

std::vector<gait::Task> stepsOf(const WalkArgs& a) {
  const bool has_sequence = a.sequence_option->count() > 0;
  if (has_sequence == !a.from_file.empty()) throw UsageError("walk: give exactly one of --sequence and --from-file");
  std::vector<gait::Task> steps;
  try {
    steps = has_sequence ? pipeline::parseSequence(a.sequence) : pipeline::readSequenceFile(a.from_file);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  if (steps.size() > kMaxSteps)
    throw UsageError("walk: " + std::to_string(steps.size()) + " steps; at most " + std::to_string(kMaxSteps) +
                     " per walk (as many as a rollout's --steps)");
  return steps;
}

void printWalkJson(const WalkArgs& a, const learn::ModelInfo& info, const sim::RolloutOptions& options,
                   const pipeline::WalkOutcome& w) {
  const sim::RolloutResult& r = w.rollout;
  nlohmann::json per_step = nlohmann::json::array();
  for (std::size_t n = 0; n < r.step_reports.size(); ++n)
    per_step.push_back(stepJson(static_cast<int>(n), r.step_reports[n], w.plan.steps[n],
                                w.polished.empty() ? std::nullopt : w.polished[n],
                                w.transitions.empty() ? std::nullopt : w.transitions[n]));
  int optimized = 0;
  for (const plan::WalkStep& s : w.plan.steps) optimized += s.optimized;
  nlohmann::json j = {{"learner", info.learner},
                      {"spec", info.spec},
                      {"cost", info.cost},
                      {"blend", a.o.blend},
                      {"polish", a.o.polish},
                      {"optimize_transitions", a.o.optimize_transitions},
                      {"transitions_optimized", optimized},
                      {"fell_at_step", r.fell ? nlohmann::json(r.fell_at_step) : nlohmann::json()},
                      {"plan_seconds", w.plan_seconds},
                      {"settings_hash", config::rolloutSettingsHash(options)},
                      {"warnings", w.warnings},
                      {"per_step", per_step}};
  j.update(rolloutMetricsJson(r));
  for (const auto& [key, path] : {std::pair{"log", &a.log}, std::pair{"plot", &a.plot}, std::pair{"animation", &a.animate}})
    if (!path->empty()) j[key] = *path;
  std::cout << j.dump() << "\n";
}

void printWalkText(const WalkArgs& a, const learn::ModelInfo& info, const pipeline::WalkOutcome& w) {
  const sim::RolloutResult& r = w.rollout;
  std::printf("walk of %zu steps, %s (%s cost, %s), %s%s\n", r.step_reports.size(), info.learner.c_str(),
              info.cost.c_str(), info.spec.c_str(),
              a.o.optimize_transitions ? "switches optimized"
              : a.o.blend              ? "switches blended"
                                       : "switches not blended",
              a.o.polish ? ", polished" : "");
  std::printf("%4s %7s %6s %5s %7s %9s %8s %9s %8s %7s %8s\n", "step", "ks_m", "kt_s", "blend", "verdict", "pitch_rad",
              "slip_m", "touch_m", "cop_m", "tau", "zmp_off");
  for (std::size_t n = 0; n < r.step_reports.size(); ++n) {
    const sim::StepReport& s = r.step_reports[n];
    const char* blend = s.blended ? "yes" : w.plan.steps[n].optimized ? "opt" : "";
    std::printf("%4zu %7.3f %6.3f %5s %7s", n, s.task.ks_m, s.task.kt_s, blend, verdictOf(s));
    if (s.reached) {
      std::printf(" %9.4f %8.4f ", s.max_pitch_error, s.max_slip);
      if (s.touchdown_seen) std::printf("%9.4f", s.touchdown_error);
      else std::printf("%9s", "-");
      std::printf(" %8.4f %7.3f %7.1f%%", s.cop_rms, s.max_torque_ratio, 100.0 * w.plan.steps[n].zmp_outside);
      if (s.cause != sim::Cause::kNone) std::printf("  %s", sim::causeName(s.cause));
    }
    std::printf("\n");
  }
  if (r.walked)
    std::printf("walked all %d steps (%.2f s simulated, %.2fx real time; planned in %.3f s)\n", r.steps, r.simulated_s,
                r.metrics.realtime_factor, w.plan_seconds);
  else if (r.fell)
    std::printf("fell at %.3f s in step %d (%s)\n", r.fell_at_s, r.fell_at_step, sim::causeName(r.cause));
  else
    std::printf("did not walk: %s beyond its threshold\n", sim::causeName(r.cause));
}

void runWalk(WalkArgs& a) {
  if (a.fallback && !a.o.polish) throw UsageError("--fallback needs --polish");
  if (a.no_second_try && !a.o.polish) throw UsageError("--no-second-try needs --polish");
  a.o.polish_options.second_try = !a.no_second_try;
  a.o.polish_options.fallback = a.fallback;
  a.o.polish_options.method = polish::parseMethod(a.polish_method);
  a.o.blend = !a.no_blend;
  if (a.o.optimize_transitions && a.no_blend)
    throw UsageError("--optimize-transitions and --no-blend exclude each other (a transition that fails is blended)");
  const std::vector<gait::Task> steps = stepsOf(a);
  const learn::Predictor predictor = loadPredictor(a.model);
  const learn::ModelInfo& info = predictor.info();
  const sim::RolloutOptions options =
      a.config.empty() ? config::fromTexts(info.config_text, info.urdf_text, "the model's config").config.rollout
                       : config::loadConfig(a.config).rollout;
  for (const auto* path : {&a.log, &a.animate, &a.plot})
    if (!path->empty() && !std::ofstream(*path)) throw UsageError("walk: cannot write '" + *path + "'");
  a.o.log = !a.log.empty() || !a.animate.empty() || !a.plot.empty();
  pipeline::WalkOutcome w;
  try {
    w = pipeline::walkSequence(predictor, steps, options, a.o);
  } catch (const learn::ModelFileError& e) {
    throw UsageError(std::string("model file '") + a.model + "': " + e.what());
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  for (const std::string& warning : w.warnings) std::fprintf(stderr, "gaitsweep: warning: %s\n", warning.c_str());
  if (!a.log.empty()) {
    std::ofstream out(a.log);
    sim::writeRolloutLog(out, w.robot, w.rollout.log);
    if (!out) throw UsageError("--log: cannot write '" + a.log + "'");
  }
  if (!a.plot.empty()) figures::writeWalkPlot(a.plot, w.robot, w.plan, w.rollout);
  if (!a.animate.empty()) figures::writeWalkAnimation(a.animate, w.robot, w.plan, w.rollout);
  if (a.json) printWalkJson(a, info, options, w);
  else printWalkText(a, info, w);
  if (!w.rollout.walked) throw ExitCode{3};
}

}  // namespace

void addWalkCommand(CLI::App& app) {
  auto a = std::make_shared<WalkArgs>();
  CLI::App* cmd = app.add_subcommand(
      "walk",
      "Walk a sequence of steps in Simbody: each gait from a model, the switches blended (eq. 10) or optimized");
  cmd->add_option("--model", a->model, "Model file (gaitsweep train / export)")->required()->check(CLI::ExistingFile);
  auto* seq = cmd->add_option("--sequence", a->sequence, "The steps, \"ks,kt;ks,kt;...\" (m, s)");
  auto* file = cmd->add_option("--from-file", a->from_file, "The steps as CSV: header ks,kt, one step per row")
                   ->check(CLI::ExistingFile);
  seq->excludes(file);
  a->sequence_option = seq;
  cmd->add_flag("--polish", a->o.polish, "Polish every step's prediction (each distinct point once) before blending");
  cmd->add_flag("--fallback", a->fallback, "With --polish: a failed polish falls back to the full multi-start solve");
  cmd->add_flag("--no-second-try", a->no_second_try,
                "With --polish: no second try (Ipopt's own start from the prediction) after a failed first");
  cmd->add_option("--polish-iterations", a->o.polish_options.max_iterations,
                  "With --polish: iterations per round of the first try (the SQP's, at most 12, and Ipopt's)")
      ->check(CLI::Range(1, 10000));
  cmd->add_option("--polish-method", a->polish_method,
                  "With --polish: sqp (a dense SQP, Ipopt where it stops short), ipopt, or auto (the method "
                  "measured best for the model's cost: today sqp for both)")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "sqp", "ipopt"}));
  cmd->add_flag("--no-blend", a->no_blend, "Switch gaits at the step boundary without blending (q jumps there)");
  cmd->add_flag("--optimize-transitions", a->o.optimize_transitions,
                "Solve every step that switches gaits as its own NLP (both ends the gaits', every constraint, the "
                "model's cost) instead of blending it; one that does not converge is blended");
  cmd->add_flag("--strict", a->o.strict, "Refuse a step outside the trained range (exit 2)");
  cmd->add_option("--config", a->config,
                  "Take the [rollout] settings from this config (default: the model's own)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--log", a->log, "Write the per-millisecond log (planned and simulated q, tau, CoP, forces) as CSV");
  cmd->add_option("--plot", a->plot, "Write a PNG: planned ZMP and simulated CoP, planned and simulated joint angles");
  cmd->add_option("--animate", a->animate,
                  "Write an animated SVG (open it in a browser): the planned and the simulated robot side by side, "
                  "with the feet, the CoP and the ZMP");
  cmd->add_flag("--json", a->json, "Print one JSON object");
  cmd->callback([a] { runWalk(*a); });
}

}  // namespace gaitsweep::cli
