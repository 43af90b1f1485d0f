gaitsweep_add_library(config
  SOURCES src/config.cpp
  PRIVATE_DEPS tomlplusplus::tomlplusplus)
