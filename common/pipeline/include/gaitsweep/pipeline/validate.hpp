#pragma once
/// \file
/// The validation stage: which gaits a finished sweep walks in Simbody (paper Sec. VII-D),
/// planned as rollout tasks that the coordinator's workers run:
///  - every grid point's optimal gait (the best result per point);
///  - at the cross-validation test points, the gait each learner's fold model predicts (the
///    setting its grid search selected, with the evaluation's folds, as `evaluate` scores it);
///  - at seeded points off the grid, the final model's gait.
/// Planning is deterministic and idempotent: a resumed validation adds nothing twice, and other
/// [rollout] settings plan a new set (each row keeps the hash of its settings).

#include <cstdint>
#include <string>

#include "gaitsweep/pipeline/pipeline.hpp"
#include "gaitsweep/sim/options.hpp"
#include "gaitsweep/store/store.hpp"

namespace gaitsweep::pipeline {

struct ValidationOptions {
  int off_grid_points = 50;  //!< final-model rollouts at seeded points off the grid
  std::uint64_t seed = 1;    //!< of those points
  bool predicted = true;     //!< also the learners' predictions (else only the optimal gaits)
  int threads = 0;           //!< fold training threads (0: all cores)
  EvaluateOptions evaluation;  //!< folds, edge and seed of the cross-validation (as evaluate ran it)
};

struct ValidationPlan {
  std::string settings_hash;
  int optimal = 0, cross_validation = 0, off_grid = 0;  //!< rollouts planned per kind
  int added = 0;                                        //!< new tasks (0 on a resume)
};

/// Plans the rollouts of a sweep whose learning stages have run (without an evaluation or a
/// model, only the optimal gaits). Throws std::invalid_argument for a database without results.
ValidationPlan planValidation(store::Store& db, const sim::RolloutOptions& settings, const ValidationOptions& options,
                              const Log& log = {});

}  // namespace gaitsweep::pipeline
