# The stages after the sweep: curation, evaluation, training (no ZeroMQ; SQL through store).
gaitsweep_add_library(pipeline
  SOURCES src/dataset.cpp src/curate.cpp src/evaluate.cpp src/stages.cpp src/predict.cpp
  DEPS gaitsweep::learn gaitsweep::store gaitsweep::config gaitsweep::gait)
