gaitsweep_add_library(gait
  SOURCES src/options.cpp src/nominal.cpp src/trajectory.cpp src/nominal_scan.cpp
  DEPS gaitsweep::model gaitsweep::spline)
