gaitsweep_add_library(spline
  SOURCES src/bspline.cpp
  DEPS Eigen3::Eigen)
