gaitsweep_add_library(config
  SOURCES src/config.cpp src/setup.cpp
  DEPS gaitsweep::gait gaitsweep::sim_options
  PRIVATE_DEPS tomlplusplus::tomlplusplus)
