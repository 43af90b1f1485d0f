gaitsweep_add_test(test_spline SOURCES test_spline.cpp DEPS gaitsweep::spline)
gaitsweep_add_test(test_dynamics SOURCES test_dynamics.cpp DEPS gaitsweep::model)
gaitsweep_add_test(test_dynamics_simbody SOURCES test_dynamics_simbody.cpp
                   DEPS gaitsweep::model gaitsweep::sim)
gaitsweep_add_test(test_no_allocation SOURCES test_no_allocation.cpp
                   DEPS gaitsweep::model gaitsweep::spline)
gaitsweep_add_test(test_nominal SOURCES test_nominal.cpp DEPS gaitsweep::gait)
gaitsweep_add_test(test_urdf_loader SOURCES test_urdf_loader.cpp DEPS gaitsweep::model)
gaitsweep_add_test(test_config SOURCES test_config.cpp DEPS gaitsweep::config)

# The command-line interface as users call it.
set(GS $<TARGET_FILE:gaitsweep>)
add_test(NAME cli_help COMMAND ${GS} --help)
set_tests_properties(cli_help PROPERTIES PASS_REGULAR_EXPRESSION "run.*robot|robot.*run")
add_test(NAME cli_run_default COMMAND ${GS} run --config configs/default.toml
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_run_default PROPERTIES
                     PASS_REGULAR_EXPRESSION "of 12 nominal steps are within")
add_test(NAME cli_run_json COMMAND ${GS} run --config configs/default.toml --json
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_run_json PROPERTIES PASS_REGULAR_EXPRESSION "\"max_torque_ratio\"")
add_test(NAME cli_robot_json COMMAND ${GS} robot --urdf models/biped6.urdf --json
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_robot_json PROPERTIES PASS_REGULAR_EXPRESSION "\"n_cyclic\": 174")
add_test(NAME cli_bad_flag COMMAND ${GS} run --dt -1)
set_tests_properties(cli_bad_flag PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli_bad_urdf COMMAND ${GS} robot --urdf tests/CMakeLists.txt
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_bad_urdf PROPERTIES WILL_FAIL TRUE)

gaitsweep_add_test(test_gait_problem SOURCES test_gait_problem.cpp DEPS gaitsweep::gait)
gaitsweep_add_test(test_gait_solve SOURCES test_gait_solve.cpp DEPS gaitsweep::gait)
