# The use cases over a sweep database: curation, neighbour seeding, evaluation, training, the learning stages, predictions and the sweep status (no ZeroMQ; SQL through store).
gaitsweep_add_library(pipeline
  SOURCES src/dataset.cpp src/neighbours.cpp src/curate.cpp src/seeding.cpp src/evaluate.cpp src/stages.cpp src/predict.cpp src/status.cpp src/rollout.cpp src/validate.cpp src/walk.cpp
  DEPS gaitsweep::learn gaitsweep::store gaitsweep::config gaitsweep::gait gaitsweep::sim gaitsweep::polish gaitsweep::plan)
