find_package(cppzmq REQUIRED)
gaitsweep_add_library(coordinator
  SOURCES src/coordinator.cpp src/local_sweep.cpp src/stages.cpp
  DEPS gaitsweep::config gaitsweep::store gaitsweep::pipeline gaitsweep::report
  PRIVATE_DEPS gaitsweep::adaptive gaitsweep::proto gaitsweep::gait gaitsweep::model gaitsweep::keys cppzmq)
