#include "gaitsweep/coordinator/stages.hpp"

namespace gaitsweep::coordinator {
namespace {

/// The stages after a sweep that ended with `outcome`.
StageReport afterSweep(Outcome outcome, store::Store& store, const config::Config& config, const StageOptions& o) {
  StageReport r;
  r.sweep = outcome;
  if (outcome == Outcome::kStopped) r.not_learned = "the sweep was stopped";
  else if (!o.learn) r.not_learned = "learning is off";
  else if (config.sweep.solver == "synthetic") r.not_learned = "the synthetic solver's results are not gaits";
  if (r.not_learned.empty()) r.learning = pipeline::runLearningStages(store, o.learning, o.log);
  return r;
}

}  // namespace

StageReport serveStages(Coordinator& coordinator, store::Store& store, const config::Config& config,
                        const StageOptions& options, const std::atomic<bool>& stop,
                        const std::function<void(const store::Progress&)>& progress) {
  return afterSweep(coordinator.serve(store, stop, progress), store, config, options);
}

StageReport runLocalStages(store::Store& store, const config::Config& config, const LocalSweepOptions& local,
                           const StageOptions& options, const std::atomic<bool>& stop,
                           const std::function<void(const store::Progress&)>& progress) {
  return afterSweep(runLocalSweep(store, config, local, stop, progress), store, config, options);
}

}  // namespace gaitsweep::coordinator
