#include "gaitsweep/pipeline/stages.hpp"

#include <chrono>

namespace gaitsweep::pipeline {

std::int64_t saveModel(store::Store& db, const TrainedModel& t) {
  store::ModelRow m;
  m.learner = t.info.learner;
  m.spec = t.info.spec;
  m.cv_mse = t.info.cv_mse;
  m.train_samples = t.info.train_samples;
  m.bytes = learn::serializeModel(*t.learner, t.info);
  return db.saveModel(m, store::now());
}

LearningReport runLearningStages(store::Store& db, const LearningOptions& options, const Log& log) {
  const config::Definition problem = sweepDefinition(db);
  EvaluateOptions eo;
  eo.quick = options.quick;
  eo.threads = options.threads;
  eo.progress = options.progress;
  eo.select = options.select;
  if (!options.learners.empty()) {
    for (const std::string& l : options.learners) {
      learn::LearnerSpec s;
      s.kind = l;
      learn::validate(s);  // names an unknown learner
    }
    eo.learners = options.learners;
  }
  LearningReport report;
  report.curation = curate(db, problem, CurateOptions{}, log);
  report.evaluation = evaluate(db, problem, eo, log);
  const LearnerResult& best = report.evaluation.overall;
  const TrainedModel t = train(loadDataset(db, problem), problem, best.spec, best.cv_mse);
  report.model_id = saveModel(db, t);
  if (!options.model_path.empty()) learn::writeModelFile(options.model_path, *t.learner, t.info);
  report.model = t.info;
  return report;
}

}  // namespace gaitsweep::pipeline
