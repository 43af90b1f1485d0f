find_package(cppzmq REQUIRED)
gaitsweep_add_library(worker
  SOURCES src/worker.cpp
  PRIVATE_DEPS gaitsweep::config gaitsweep::sim gaitsweep::gait gaitsweep::model gaitsweep::proto gaitsweep::keys cppzmq)
target_compile_definitions(gaitsweep_worker PRIVATE GAITSWEEP_VERSION="${PROJECT_VERSION}")
