add_executable(gaitsweep main.cpp signals.cpp cmd_run.cpp cmd_robot.cpp cmd_solve.cpp cmd_sweep.cpp cmd_learn.cpp cmd_sim.cpp cmd_walk.cpp cmd_report.cpp data_files.cpp)
target_compile_options(gaitsweep PRIVATE ${GAITSWEEP_WARNINGS})
target_compile_definitions(gaitsweep PRIVATE GAITSWEEP_VERSION="${PROJECT_VERSION}")
target_link_libraries(gaitsweep PRIVATE gaitsweep::config gaitsweep::model gaitsweep::spline
                                        gaitsweep::gait gaitsweep::store gaitsweep::coordinator gaitsweep::worker gaitsweep::keys gaitsweep::learn gaitsweep::pipeline gaitsweep::sim gaitsweep::figures gaitsweep::report gaitsweep::adaptive gaitsweep::dashboard CLI11::CLI11 nlohmann_json::nlohmann_json)
# The installed binary finds libhsl.so, the solver's KKT door (common/kkt), in <libdir>/gaitsweep.
set_target_properties(gaitsweep PROPERTIES INSTALL_RPATH "$ORIGIN/../${GAITSWEEP_PRIVATE_LIBDIR}")
install(TARGETS gaitsweep RUNTIME DESTINATION bin)
