#include "gaitsweep/coordinator/stages.hpp"

#include <functional>

#include "gaitsweep/adaptive/adaptive.hpp"

namespace gaitsweep::coordinator {
namespace {

std::string whyNot(Outcome outcome, const config::Config& config, bool wanted, const char* off) {
  if (outcome == Outcome::kStopped) return "the sweep was stopped";
  if (!wanted) return off;
  if (config.sweep.solver == "synthetic") return "the synthetic solver's results are not gaits";
  return "";
}

/// The learning stages after a sweep that ended with `outcome`, and the validation's plan.
/// `pump` (if any) is called between the learning's steps.
StageReport afterSweep(Outcome outcome, store::Store& store, const config::Config& config, const StageOptions& o,
                       const std::function<void()>& pump = {}) {
  StageReport r;
  r.sweep = outcome;
  r.not_learned = whyNot(outcome, config, o.learn, "learning is off");
  if (r.not_learned.empty()) {
    pipeline::LearningOptions learning = o.learning;
    pipeline::Log log = o.log;
    if (pump) {
      learning.progress = [&](int done, int total) {
        pump();
        if (o.learning.progress) o.learning.progress(done, total);
      };
      log = [&](const std::string& line) {
        pump();
        if (o.log) o.log(line);
      };
    }
    r.learning = pipeline::runLearningStages(store, learning, log);
  }
  r.not_validated = whyNot(outcome, config, o.validate, "validation is off");
  if (r.not_validated.empty()) {
    pipeline::ValidationOptions v = o.validation;
    v.predicted = config.validation.predicted && r.learning.has_value();
    v.off_grid_points = config.validation.off_grid_points;
    v.seed = config.validation.seed;
    v.threads = o.learning.threads;
    r.validation = pipeline::planValidation(store, config.rollout, v, o.log);
  }
  return r;
}

/// The report, last: a failure to write it is told, not fatal (the sweep's results are safe
/// in the database, and `gaitsweep report` writes it again).
void writeReport(StageReport& r, const store::Store& store, const StageOptions& o, bool stopped) {
  if (!o.report) {
    r.not_reported = "the report is off";
    return;
  }
  if (stopped) {
    r.not_reported = "the job was stopped";
    return;
  }
  try {
    r.report = report::writeReport(store, o.reporting);
    if (o.log) o.log("report: " + r.report->index + " (" + std::to_string(r.report->figures.size()) + " figure files)");
  } catch (const std::exception& e) {
    r.not_reported = e.what();
    if (o.log) o.log(std::string("report: not written: ") + e.what());
  }
}

bool validates(const config::Config& config, const StageOptions& o) {
  return o.validate && config.sweep.solver != "synthetic";
}

bool adapts(const config::Config& config) {
  return config.sweep.adaptive.enabled() && config.sweep.solver != "synthetic";
}

/// The adaptive rounds after the grid ([sweep.adaptive]): each plans its points (or ends the
/// rounds) and `serve` solves them. A resumed job continues after the last planned round.
Outcome adaptiveRounds(Outcome outcome, store::Store& store, const config::Config& config, const StageOptions& o,
                       StageReport& r, const std::function<Outcome()>& serve, const std::function<void()>& pump = {}) {
  if (!config.sweep.adaptive.enabled()) return outcome;
  if (config.sweep.solver == "synthetic") {
    r.adaptive_stop = "the synthetic solver's results are not gaits";
    return outcome;
  }
  adaptive::RoundOptions ro;
  ro.threads = o.learning.threads;
  ro.pump = pump;
  ro.log = o.log;
  while (outcome != Outcome::kStopped) {
    const adaptive::RoundOutcome round = adaptive::planNextRound(store, config, ro);
    r.adaptive_rounds = round.row.round - (round.points.empty() ? 1 : 0);
    if (round.points.empty()) {
      r.adaptive_stop = round.row.stop_reason;
      if (o.log) o.log("adaptive rounds ended after round " + std::to_string(r.adaptive_rounds) + ": " + round.row.stop_reason);
      break;
    }
    if (o.log)
      o.log("adaptive round " + std::to_string(round.row.round) + ": " + std::to_string(round.points.size()) +
            " points added (" + round.row.criterion + ")");
    outcome = serve();
  }
  return outcome;
}

}  // namespace

Outcome StageReport::overall() const {
  if (!validation) return sweep;
  if (validated == Outcome::kStopped) return Outcome::kStopped;
  return sweep == Outcome::kComplete ? validated : sweep;
}

StageReport serveStages(Coordinator& coordinator, store::Store& store, const config::Config& config,
                        const StageOptions& options, const std::atomic<bool>& stop,
                        const std::function<void(const store::Progress&)>& progress) {
  const auto pump = [&] { coordinator.pump(store); };
  const auto serve = [&] { return coordinator.serve(store, stop, progress); };
  coordinator.setShutdownWhenComplete(!validates(config, options) && !adapts(config));
  StageReport rounds;
  const Outcome sweep = adaptiveRounds(serve(), store, config, options, rounds, serve, pump);
  // The workers wait for the validation: the learning keeps them connected.
  StageReport r = afterSweep(sweep, store, config, options, pump);
  r.adaptive_rounds = rounds.adaptive_rounds;
  r.adaptive_stop = rounds.adaptive_stop;
  coordinator.setShutdownWhenComplete(true);
  // Without a validation after the rounds, one more turn tells the workers to shut down.
  if (!r.validation && adapts(config) && sweep != Outcome::kStopped && !stop.load()) serve();
  if (r.validation) r.validated = coordinator.serve(store, stop, progress);
  writeReport(r, store, options, r.overall() == Outcome::kStopped || stop.load());
  return r;
}

StageReport runLocalStages(store::Store& store, const config::Config& config, const LocalSweepOptions& local,
                           const StageOptions& options, const std::atomic<bool>& stop,
                           const std::function<void(const store::Progress&)>& progress) {
  const auto serve = [&] { return runLocalSweep(store, config, local, stop, progress); };
  StageReport rounds;
  const Outcome sweep = adaptiveRounds(serve(), store, config, options, rounds, serve);
  StageReport r = afterSweep(sweep, store, config, options);
  r.adaptive_rounds = rounds.adaptive_rounds;
  r.adaptive_stop = rounds.adaptive_stop;
  if (r.validation) r.validated = runLocalSweep(store, config, local, stop, progress);
  writeReport(r, store, options, r.overall() == Outcome::kStopped || stop.load());
  return r;
}

}  // namespace gaitsweep::coordinator
