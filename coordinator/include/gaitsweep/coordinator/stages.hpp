#pragma once
/// \file
/// The coordinator owns the stage transitions: the sweep, then, once it has finished, the
/// learning stages (curation, evaluation, the best model), then the validation (rollouts of the
/// optimal and predicted gaits, served to the same workers as tasks), whether it serves remote
/// workers or local ones (`gaitsweep run`), and last the report (<db>.report/) of whatever
/// the stages left in the database.

#include <atomic>
#include <functional>
#include <optional>
#include <string>

#include "gaitsweep/config/config.hpp"
#include "gaitsweep/coordinator/coordinator.hpp"
#include "gaitsweep/coordinator/local_sweep.hpp"
#include "gaitsweep/pipeline/stages.hpp"
#include "gaitsweep/pipeline/validate.hpp"
#include "gaitsweep/report/report.hpp"
#include "gaitsweep/store/store.hpp"

namespace gaitsweep::coordinator {

struct StageOptions {
  bool learn = true;                   //!< run the learning stages when the sweep has finished
  pipeline::LearningOptions learning;
  bool validate = true;                //!< then walk the optimal and predicted gaits (rollout tasks)
  pipeline::ValidationOptions validation;
  bool report = true;                  //!< last, write the report (not after a stop)
  report::ReportOptions reporting;
  pipeline::Log log;                   //!< the learning and validation stages' lines
};

struct StageReport {
  Outcome sweep = Outcome::kStopped;  //!< of the grid and the adaptive rounds
  int adaptive_rounds = 0;            //!< rounds that added points ([sweep.adaptive])
  std::string adaptive_stop;          //!< why the rounds ended ("" without rounds, or stopped)
  int seeding_rounds = 0;             //!< neighbour seeding rounds planned ([sweep.seeding])
  std::string seeding_stop;           //!< why they ended ("" without them, or stopped)
  std::optional<pipeline::LearningReport> learning;  //!< when the learning stages ran
  std::string not_learned;                           //!< why they did not ("" when they did)
  std::optional<pipeline::ValidationPlan> validation;  //!< when the validation ran
  Outcome validated = Outcome::kStopped;               //!< how its rollouts ended
  std::string not_validated;                           //!< why it did not run ("" when it did)
  std::optional<report::ReportOutcome> report;         //!< when the report was written
  std::string not_reported;                            //!< why not ("" when it was): off, stopped, or its error
  /// The outcome of the whole job: the sweep's, unless the validation ran and did worse.
  Outcome overall() const;
};

/// Serves the sweep in `store`, then its adaptive rounds ([sweep.adaptive]), then its neighbour
/// seeding rounds ([sweep.seeding]) and, when it has finished (complete, or incomplete: the learners
/// train on what there is) and options.learn is set, runs the learning stages; then, with
/// options.validate, plans the validation's rollouts and serves them. Neither runs after a
/// stop, nor for the synthetic solver (its results are not gaits). The workers get their
/// Shutdown only after the last stage.
StageReport serveStages(Coordinator& coordinator, store::Store& store, const config::Config& config,
                        const StageOptions& options, const std::atomic<bool>& stop,
                        const std::function<void(const store::Progress&)>& progress = {});

/// The same with local workers (runLocalSweep).
StageReport runLocalStages(store::Store& store, const config::Config& config, const LocalSweepOptions& local,
                           const StageOptions& options, const std::atomic<bool>& stop,
                           const std::function<void(const store::Progress&)>& progress = {});

}  // namespace gaitsweep::coordinator
