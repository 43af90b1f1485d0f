#pragma once
/// \file
/// The learning stages as one use case over a finished sweep's database: curation, evaluation
/// and the best learner trained on every kept point, stored as a model row (and a file). The
/// coordinator runs it when a sweep has finished; `evaluate` runs it on its own.

#include <cstdint>
#include <string>
#include <vector>

#include "gaitsweep/pipeline/pipeline.hpp"
#include "gaitsweep/store/store.hpp"

namespace gaitsweep::pipeline {

struct LearningOptions {
  std::string model_path;             //!< also write the model file here ("": only the database)
  bool quick = false;                 //!< small hyperparameter grids (smoke runs)
  std::vector<std::string> learners;  //!< only these kinds (empty: all); the others' rows are kept
  int threads = 0;                    //!< evaluation threads; 0: all cores
  ProgressFn progress;                //!< the evaluation's steps (see EvaluateOptions::progress)
  std::string select = "mse";         //!< how the stored learner is chosen (EvaluateOptions::select)
};

struct LearningReport {
  CurationReport curation;
  EvaluationReport evaluation;
  learn::ModelInfo model;    //!< the trained model's description
  std::int64_t model_id = 0;  //!< its row in the model table
};

/// Throws std::invalid_argument naming an unknown learner, or a database without enough
/// results. `log` receives one line per measured setting.
LearningReport runLearningStages(store::Store& db, const LearningOptions& options, const Log& log = {});

/// Stores a trained model as a row of the model table (the one place such a row is built);
/// returns its id.
std::int64_t saveModel(store::Store& db, const TrainedModel& model);

}  // namespace gaitsweep::pipeline
