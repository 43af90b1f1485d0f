#include "gaitsweep/coordinator/stages.hpp"

#include <functional>

#include "gaitsweep/adaptive/adaptive.hpp"
#include "gaitsweep/pipeline/seeding.hpp"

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

bool seeds(const config::Config& config) {
  return config.sweep.seeding.enabled() && config.sweep.solver != "synthetic";
}

/// How the grid, its adaptive rounds and its seeding rounds ended.
struct Rounds {
  Outcome outcome = Outcome::kStopped;
  int rounds = 0;    //!< rounds that added points
  std::string stop;  //!< why the rounds ended ("" without rounds, or stopped)
  int seeding_rounds = 0;    //!< seeding rounds planned
  std::string seeding_stop;  //!< why they ended ("" without them, or stopped)
};

/// The adaptive rounds after the grid ([sweep.adaptive]), whose serve ended with `outcome`:
/// each plans its points (or ends the rounds) and `serve` solves them. A resumed job continues
/// after the last planned round.
Rounds adaptiveRounds(Outcome outcome, store::Store& store, const config::Config& config, const StageOptions& o,
                      const std::function<Outcome()>& serve, const std::function<void()>& pump = {}) {
  Rounds r;
  r.outcome = outcome;
  if (!config.sweep.adaptive.enabled()) return r;
  if (!adapts(config)) {
    r.stop = "the synthetic solver's results are not gaits";
    return r;
  }
  adaptive::RoundOptions ro;
  ro.threads = o.learning.threads;
  ro.pump = pump;
  ro.log = o.log;
  while (r.outcome != Outcome::kStopped) {
    const adaptive::RoundOutcome round = adaptive::planNextRound(store, config, ro);
    r.rounds = round.row.round - (round.points.empty() ? 1 : 0);
    if (round.points.empty()) {
      r.stop = round.row.stop_reason;
      if (o.log) o.log("adaptive rounds ended after round " + std::to_string(r.rounds) + ": " + r.stop);
      break;
    }
    if (o.log)
      o.log("adaptive round " + std::to_string(round.row.round) + ": " + std::to_string(round.points.size()) +
            " points added (" + round.row.criterion + ")");
    r.outcome = serve();
  }
  return r;
}

/// The neighbour seeding rounds after the grid and its adaptive rounds ([sweep.seeding]): each
/// plans its refine tasks (or ends the rounds) and `serve` solves them. A resumed job
/// continues after the last planned round.
void seedingRounds(Rounds& r, store::Store& store, const config::Config& config, const StageOptions& o,
                   const std::function<Outcome()>& serve) {
  if (!config.sweep.seeding.enabled()) return;
  if (!seeds(config)) {
    r.seeding_stop = "the synthetic solver's results are not gaits";
    return;
  }
  while (r.outcome != Outcome::kStopped) {
    const pipeline::SeedingRound round = pipeline::planSeedingRound(store, config);
    r.seeding_rounds = round.round;
    if (round.tasks == 0) {
      r.seeding_stop = round.stop.empty() ? "no_gain" : round.stop;
      if (o.log)
        o.log("seeding rounds ended after round " + std::to_string(round.round) + ": " + r.seeding_stop +
              (round.round > 0 ? " (its refines lowered the best of " + std::to_string(round.improved) + " points)" : ""));
      break;
    }
    if (o.log)
      o.log("seeding round " + std::to_string(round.round) + ": " + std::to_string(round.tasks) +
            " refine tasks from the best of " + std::to_string(round.sources) + " points" +
            (round.round > 1 ? " (whose best fell in round " + std::to_string(round.round - 1) + ")" : ""));
    r.outcome = serve();
  }
}

/// The learning stages after the grid and its rounds, with the rounds' count in the report.
StageReport afterRounds(const Rounds& rounds, store::Store& store, const config::Config& config,
                        const StageOptions& o, const std::function<void()>& pump = {}) {
  StageReport r = afterSweep(rounds.outcome, store, config, o, pump);
  r.adaptive_rounds = rounds.rounds;
  r.adaptive_stop = rounds.stop;
  r.seeding_rounds = rounds.seeding_rounds;
  r.seeding_stop = rounds.seeding_stop;
  return r;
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
  coordinator.setShutdownWhenComplete(!validates(config, options) && !adapts(config) && !seeds(config));
  Rounds rounds = adaptiveRounds(serve(), store, config, options, serve, pump);
  seedingRounds(rounds, store, config, options, serve);
  // The workers wait for the validation: the learning keeps them connected.
  StageReport r = afterRounds(rounds, store, config, options, pump);
  coordinator.setShutdownWhenComplete(true);
  // Without a validation after the rounds, one more turn tells the workers to shut down.
  if (!r.validation && (adapts(config) || seeds(config)) && rounds.outcome != Outcome::kStopped && !stop.load())
    serve();
  if (r.validation) r.validated = coordinator.serve(store, stop, progress);
  writeReport(r, store, options, r.overall() == Outcome::kStopped || stop.load());
  return r;
}

StageReport runLocalStages(store::Store& store, const config::Config& config, const LocalSweepOptions& local,
                           const StageOptions& options, const std::atomic<bool>& stop,
                           const std::function<void(const store::Progress&)>& progress) {
  const auto serve = [&] { return runLocalSweep(store, config, local, stop, progress); };
  Rounds rounds = adaptiveRounds(serve(), store, config, options, serve);
  seedingRounds(rounds, store, config, options, serve);
  StageReport r = afterRounds(rounds, store, config, options);
  if (r.validation) r.validated = runLocalSweep(store, config, local, stop, progress);
  writeReport(r, store, options, r.overall() == Outcome::kStopped || stop.load());
  return r;
}

}  // namespace gaitsweep::coordinator
