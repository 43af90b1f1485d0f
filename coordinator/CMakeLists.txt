find_package(cppzmq REQUIRED)
gaitsweep_add_library(coordinator
  SOURCES src/coordinator.cpp src/local_sweep.cpp
  DEPS gaitsweep::config gaitsweep::store
  PRIVATE_DEPS gaitsweep::proto gaitsweep::gait gaitsweep::model gaitsweep::keys cppzmq)
