# Pictures: line charts as PNG (Cairo) and the walk's plot and animation (SVG with SMIL).
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
gaitsweep_add_library(figures
  SOURCES src/plot.cpp src/walk_figures.cpp
  DEPS gaitsweep::sim gaitsweep::plan gaitsweep::model
  PRIVATE_DEPS PkgConfig::CAIRO)
