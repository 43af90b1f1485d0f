# The rollout options and their names, without Simbody: what the config reader needs.
gaitsweep_add_library(sim_options SOURCES src/options.cpp)
gaitsweep_add_library(sim
  SOURCES src/simbody_biped.cpp src/sole_contact.cpp src/rollout.cpp
  DEPS Eigen3::Eigen gaitsweep::model gaitsweep::gait gaitsweep::plan gaitsweep::sim_options
  PRIVATE_DEPS SimTKsimbody urdfdom::urdfdom_model)
# Debian's SimTKcommon is built without NDEBUG, and the layout of its inline StateImpl depends on
# it: every translation unit that includes Simbody's headers must be compiled without NDEBUG
# too (gaitsweep_use_simbody), or the executable's copies of those inline functions break
# Simbody's own. The public headers rollout.hpp and options.hpp include no Simbody header.
function(gaitsweep_use_simbody target)
  target_link_libraries(${target} PRIVATE SimTKsimbody)
  # Simbody's headers use std::iterator (deprecated in C++17).
  target_compile_options(${target} PRIVATE -UNDEBUG -Wno-deprecated-declarations)
endfunction()
gaitsweep_use_simbody(gaitsweep_sim)
