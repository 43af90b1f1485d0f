add_executable(gaitsweep-bench bench_dynamics.cpp)
target_compile_options(gaitsweep-bench PRIVATE ${GAITSWEEP_WARNINGS})
target_compile_definitions(gaitsweep-bench PRIVATE GAITSWEEP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(gaitsweep-bench PRIVATE gaitsweep::gait gaitsweep::model gaitsweep::spline benchmark::benchmark)

add_executable(gaitsweep-solve-bench bench_solve.cpp)
target_compile_options(gaitsweep-solve-bench PRIVATE ${GAITSWEEP_WARNINGS})
target_compile_definitions(gaitsweep-solve-bench PRIVATE GAITSWEEP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(gaitsweep-solve-bench PRIVATE gaitsweep::config gaitsweep::gait nlohmann_json::nlohmann_json)

add_executable(gaitsweep-learn-bench bench_learn.cpp)
target_compile_options(gaitsweep-learn-bench PRIVATE ${GAITSWEEP_WARNINGS})
find_package(libsvm REQUIRED)
target_link_libraries(gaitsweep-learn-bench PRIVATE gaitsweep::learn benchmark::benchmark libsvm::libsvm)

find_package(cppzmq REQUIRED)
add_executable(gaitsweep-peers hostile_peers.cpp)
target_compile_options(gaitsweep-peers PRIVATE ${GAITSWEEP_WARNINGS})
target_link_libraries(gaitsweep-peers PRIVATE gaitsweep::proto cppzmq)

add_executable(gaitsweep-svr-fit-bench bench_svr_fit.cpp)
target_compile_options(gaitsweep-svr-fit-bench PRIVATE ${GAITSWEEP_WARNINGS})
target_link_libraries(gaitsweep-svr-fit-bench PRIVATE gaitsweep::learn gaitsweep::pipeline gaitsweep::store
                                                      benchmark::benchmark libsvm::libsvm)

add_executable(gaitsweep-rollout-bench bench_rollout.cpp)
target_compile_options(gaitsweep-rollout-bench PRIVATE ${GAITSWEEP_WARNINGS})
target_compile_definitions(gaitsweep-rollout-bench PRIVATE GAITSWEEP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(gaitsweep-rollout-bench PRIVATE gaitsweep::sim gaitsweep::gait gaitsweep::spline gaitsweep::model
                                                      benchmark::benchmark)

add_executable(gaitsweep-polish-bench bench_polish.cpp)
target_compile_options(gaitsweep-polish-bench PRIVATE ${GAITSWEEP_WARNINGS})
target_link_libraries(gaitsweep-polish-bench PRIVATE gaitsweep::polish gaitsweep::config gaitsweep::gait
                                                     nlohmann_json::nlohmann_json)

# Latency through the shared library that `cmake --install` installs (gaitsweep::predictor).
add_executable(gaitsweep-embed-bench bench_embed.cpp)
target_compile_options(gaitsweep-embed-bench PRIVATE ${GAITSWEEP_WARNINGS})
target_link_libraries(gaitsweep-embed-bench PRIVATE gaitsweep::predictor benchmark::benchmark)

# Planning a 20-step walk from a model: prediction + blend + inverse dynamics at 1 kHz.
add_executable(gaitsweep-walk-bench bench_walk.cpp)
target_compile_options(gaitsweep-walk-bench PRIVATE ${GAITSWEEP_WARNINGS})
target_link_libraries(gaitsweep-walk-bench PRIVATE gaitsweep::plan benchmark::benchmark)

add_executable(gaitsweep-kkt-bench bench_kkt.cpp)
target_compile_options(gaitsweep-kkt-bench PRIVATE ${GAITSWEEP_WARNINGS})
target_compile_definitions(gaitsweep-kkt-bench PRIVATE GAITSWEEP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(gaitsweep-kkt-bench PRIVATE gaitsweep::gait gaitsweep::kkt gaitsweep::model gaitsweep::spline
                      benchmark::benchmark)

# The polish's SQP at one task point, iteration by iteration (its header is private to the library).
add_executable(gaitsweep-sqp-trace sqp_trace.cpp)
target_compile_options(gaitsweep-sqp-trace PRIVATE ${GAITSWEEP_WARNINGS})
target_include_directories(gaitsweep-sqp-trace PRIVATE ${PROJECT_SOURCE_DIR}/common/polish/src)
target_link_libraries(gaitsweep-sqp-trace PRIVATE gaitsweep::polish gaitsweep::config gaitsweep::gait)
