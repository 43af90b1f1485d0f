# The stages after the sweep: curation, evaluation, training (no ZeroMQ; SQL through store).
gaitsweep_add_library(pipeline
  SOURCES src/problem.cpp src/curate.cpp src/evaluate.cpp
  DEPS gaitsweep::learn gaitsweep::store gaitsweep::config gaitsweep::gait)
