# The walk planner: sequences of steps, the switches between gaits blended (eq. 10), inverse
# dynamics on the blended motion; and the Planner over a model file's Predictor.
gaitsweep_add_library(plan
  SOURCES src/walk.cpp src/planner.cpp
  DEPS gaitsweep::gait gaitsweep::learn gaitsweep::model gaitsweep::spline)
