gaitsweep_add_library(config
  SOURCES src/config.cpp src/setup.cpp
  DEPS gaitsweep::gait gaitsweep::sim
  PRIVATE_DEPS tomlplusplus::tomlplusplus)
