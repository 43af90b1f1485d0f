# Predict and polish: a model's prediction made dense-feasible by a short warm-started Ipopt solve
# (Ipopt stays private, so that the predictor a planner embeds never needs it).
gaitsweep_add_library(polish
  SOURCES src/polish.cpp src/sqp.cpp src/dual_qp.cpp
  DEPS gaitsweep::learn Eigen3::Eigen
  PRIVATE_DEPS gaitsweep::config gaitsweep::gait)
