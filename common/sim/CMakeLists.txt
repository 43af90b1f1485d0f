gaitsweep_add_library(sim
  SOURCES src/simbody_biped.cpp
  DEPS Eigen3::Eigen SimTKsimbody
  PRIVATE_DEPS urdfdom::urdfdom_model)
# Simbody's headers use std::iterator (deprecated in C++17).
target_compile_options(gaitsweep_sim PUBLIC -Wno-deprecated-declarations)
