find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)

gaitsweep_add_library(gait
  SOURCES src/options.cpp src/nominal.cpp src/trajectory.cpp src/nominal_scan.cpp
          src/problem.cpp src/solver.cpp src/global_search.cpp src/transition.cpp
  DEPS gaitsweep::model gaitsweep::spline
  PRIVATE_DEPS PkgConfig::IPOPT gaitsweep::kkt_ma27)
