# Adaptive sampling of the task space: rounds of task points placed where the learned model is
# least trustworthy, and the held-out assessment of a model's predictions (no ZeroMQ).
gaitsweep_add_library(adaptive
  SOURCES src/adaptive.cpp src/assess.cpp
  DEPS gaitsweep::pipeline gaitsweep::learn gaitsweep::store gaitsweep::config gaitsweep::gait)
