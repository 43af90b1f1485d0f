gaitsweep_add_test(test_spline SOURCES test_spline.cpp DEPS gaitsweep::spline)
gaitsweep_add_test(test_dynamics SOURCES test_dynamics.cpp DEPS gaitsweep::model)
gaitsweep_add_test(test_dynamics_simbody SOURCES test_dynamics_simbody.cpp
                   DEPS gaitsweep::model gaitsweep::sim)
gaitsweep_use_simbody(test_dynamics_simbody)
gaitsweep_add_test(test_no_allocation SOURCES test_no_allocation.cpp
                   DEPS gaitsweep::model gaitsweep::spline gaitsweep::gait)
gaitsweep_add_test(test_nominal SOURCES test_nominal.cpp DEPS gaitsweep::gait)
gaitsweep_add_test(test_urdf_loader SOURCES test_urdf_loader.cpp DEPS gaitsweep::model)
gaitsweep_add_test(test_config SOURCES test_config.cpp DEPS gaitsweep::config)

# The command-line interface as users call it.
set(GS $<TARGET_FILE:gaitsweep>)
# cli_expect(NAME CODE REGEX ARGS...): `gaitsweep ARGS...` exits with CODE (not merely
# non-zero: a crash does not pass) and its output matches REGEX.
function(cli_expect name code regex)
  string(REPLACE ";" " " args "${ARGN}")
  add_test(NAME ${name} COMMAND sh -c "$<TARGET_FILE:gaitsweep> ${args} 2>&1; echo exit=$?"
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(${name} PROPERTIES PASS_REGULAR_EXPRESSION "${regex}.*exit=${code}\n")
endfunction()
add_test(NAME cli_help COMMAND ${GS} --help)
set_tests_properties(cli_help PROPERTIES PASS_REGULAR_EXPRESSION
                     "run.*scan.*robot.*solve.*coordinator.*worker.*status.*best")
add_test(NAME cli_scan_default COMMAND ${GS} scan --config configs/default.toml
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_scan_default PROPERTIES
                     PASS_REGULAR_EXPRESSION "of 12 nominal steps are within")
add_test(NAME cli_scan_json COMMAND ${GS} scan --config configs/default.toml --json
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_scan_json PROPERTIES PASS_REGULAR_EXPRESSION "\"max_torque_ratio\"")
# The README's main job on the default config, into a fresh database, then status and best.
add_test(NAME cli_run_default
         COMMAND sh -c "rm -rf run_default.db*; $<TARGET_FILE:gaitsweep> run --config ${PROJECT_SOURCE_DIR}/configs/default.toml --db run_default.db"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
# It ends with the validation: every optimal gait of the default grid walks 10 steps in Simbody.
set_tests_properties(cli_run_default PROPERTIES PASS_REGULAR_EXPRESSION
                     "sweep complete: 36 tasks done, 0 failed.*validation complete: 34 rollouts done, 0 failed.*optimal +- +12 +12 +100.0%.*report: run_default.db.report/index.html"
                     FIXTURES_SETUP run_db TIMEOUT 900)
add_test(NAME cli_status_json COMMAND ${GS} status --db run_default.db --json
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(cli_status_json PROPERTIES FIXTURES_REQUIRED run_db PASS_REGULAR_EXPRESSION
  "\"eta_seconds\":0.*\"points_total\":12.*\"tasks_done\":36.*\"tasks_failed\":0.*\"tasks_leased\":0.*\"tasks_pending\":0.*\"tasks_total\":36.*\"workers_alive\"")
add_test(NAME cli_best_nearest COMMAND sh -c "$<TARGET_FILE:gaitsweep> best --db run_default.db --ks 0.5 --kt 0.8 --json 2>&1"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(cli_best_nearest PROPERTIES FIXTURES_REQUIRED run_db PASS_REGULAR_EXPRESSION
  "nearest is \\(0.4, 0.79\\).*\"ks\":0[.](4|39).*\"max_violation\".*\"p\":\\[")
add_test(NAME cli_best_csv COMMAND ${GS} best --db run_default.db --csv
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(cli_best_csv PROPERTIES FIXTURES_REQUIRED run_db PASS_REGULAR_EXPRESSION
                     "^ks,kt,cost,max_violation,max_violation_dense,kind,result_id,p0,")
add_test(NAME cli_robot_json COMMAND ${GS} robot --urdf models/biped6.urdf --json
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_robot_json PROPERTIES PASS_REGULAR_EXPRESSION "\"n_cyclic\": 174")
cli_expect(cli_bad_flag 2 "--workers: Value 0 not in range 1 to 256" run --workers 0)
cli_expect(cli_unknown_flag 2 "The following arguments were not expected: 0.1 --dt" run --dt 0.1)
cli_expect(cli_evaluate_bad_select 2 "--select: luck not in [{]mse,violation[}]" evaluate --select luck)
cli_expect(cli_run_bad_select 2 "--select: luck not in [{]mse,violation[}]" run --select luck)
cli_expect(cli_bad_urdf 2 "URDF 'tests/CMakeLists.txt': parse error" robot --urdf tests/CMakeLists.txt)

gaitsweep_add_test(test_gait_problem SOURCES test_gait_problem.cpp DEPS gaitsweep::gait)
gaitsweep_add_test(test_gait_solve SOURCES test_gait_solve.cpp DEPS gaitsweep::gait)
# The polish's QP and SQP are private to the library: the test reads their headers from its sources.
gaitsweep_add_test(test_polish SOURCES test_polish.cpp DEPS gaitsweep::polish gaitsweep::gait)
target_include_directories(test_polish PRIVATE ${PROJECT_SOURCE_DIR}/common/polish/src)
gaitsweep_add_test(test_kkt SOURCES test_kkt.cpp DEPS gaitsweep::kkt gaitsweep::kkt_ma27 gaitsweep::gait)

# gaitsweep solve: JSON interface, trajectory file, and clear errors with exit code 2.
add_test(NAME cli_solve_json COMMAND ${GS} solve --ks 0.6 --kt 0.8 --cost velocity --seed 1
         --json --trajectory ${CMAKE_CURRENT_BINARY_DIR}/solve_trajectory.csv
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_solve_json PROPERTIES PASS_REGULAR_EXPRESSION
  "\"status\":\"success\".*\"cost\":.*\"max_violation\":.*\"max_violation_dense\":.*\"iterations\":.*\"seconds\":|\"cost\":.*\"status\":\"success\"")
add_test(NAME cli_solve_trajectory_header COMMAND head -c 200 ${CMAKE_CURRENT_BINARY_DIR}/solve_trajectory.csv)
set_tests_properties(cli_solve_trajectory_header PROPERTIES DEPENDS cli_solve_json
                     PASS_REGULAR_EXPRESSION "^t_s,phase,force_share,moment_share,q_left_hip")
cli_expect(cli_solve_bad_cost 2 "cost 'energy' is unknown; allowed: velocity, torque" solve --cost energy)
cli_expect(cli_solve_bad_ks 2 "--ks: '3.0' is out of range; allowed: a finite number in \\[0, 1.5\\] m" solve --ks 3.0)
cli_expect(cli_solve_bad_flag 2 "--kt: 'abc' is not a number" solve --kt abc)

find_package(SQLite3 REQUIRED)
gaitsweep_add_test(test_store SOURCES test_store.cpp DEPS gaitsweep::store SQLite::SQLite3)
gaitsweep_add_test(test_wire SOURCES test_wire.cpp DEPS gaitsweep::proto)

find_package(cppzmq REQUIRED)
gaitsweep_add_test(test_service SOURCES test_service.cpp
                   DEPS gaitsweep::coordinator gaitsweep::store gaitsweep::proto gaitsweep::config gaitsweep::gait cppzmq
                        SQLite::SQLite3)
target_compile_definitions(test_service PRIVATE GAITSWEEP_BINARY="$<TARGET_FILE:gaitsweep>")
add_dependencies(test_service gaitsweep)
gaitsweep_add_test(test_service_hostile SOURCES test_service_hostile.cpp
                   DEPS gaitsweep::coordinator gaitsweep::store gaitsweep::proto gaitsweep::model cppzmq SQLite::SQLite3)
target_compile_definitions(test_service_hostile PRIVATE GAITSWEEP_BINARY="$<TARGET_FILE:gaitsweep>")
add_dependencies(test_service_hostile gaitsweep)

# Separate hosts on veth links (network namespaces); skipped where they cannot be made.
add_test(NAME service_netns_cut_link
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_sweep.sh $<TARGET_FILE:gaitsweep> ${PROJECT_SOURCE_DIR})
set_tests_properties(service_netns_cut_link PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)

# The Slurm recipe on a real Slurm that the test starts itself (one node, munge): the default
# config to completion, a SIGKILLed worker, scancel and resubmit, two concurrent jobs, one task.
add_test(NAME slurm_recipe_on_a_real_slurm
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm_recipe.sh $<TARGET_FILE:gaitsweep> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/slurm)
set_tests_properties(slurm_recipe_on_a_real_slurm PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 1200
                     PASS_REGULAR_EXPRESSION "slurm recipe ok")

add_test(NAME deploy_recipes_parse COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/deploy_recipes.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(deploy_recipes_parse PROPERTIES PASS_REGULAR_EXPRESSION "deploy recipes ok")

gaitsweep_add_test(test_learn SOURCES test_learn.cpp DEPS gaitsweep::learn nlohmann_json::nlohmann_json)
# The SVR dual solver is private to learn: its test reads the module's src/ and compares with libsvm.
find_package(libsvm REQUIRED)
gaitsweep_add_test(test_smo SOURCES test_smo.cpp DEPS gaitsweep::learn libsvm::libsvm)
target_include_directories(test_smo PRIVATE ${PROJECT_SOURCE_DIR}/common/learn/src)
gaitsweep_add_test(test_model_file SOURCES test_model_file.cpp
                   DEPS gaitsweep::learn gaitsweep::config gaitsweep::model gaitsweep::proto gaitsweep::plan)

# The learning stages that `run` ends with, on the default run's database and model.
set(GSB $<TARGET_FILE:gaitsweep>)
set(LEARN_TESTS)
# A shell check in the build tree that needs a fixture's files and passes on a regex. The
# commands and regexes below are written for two rounds of escape processing: the call of the
# wrapper (a function: its arguments reach fixture_test as values) and this macro's body.
macro(fixture_test fixture name cmd regex)
  add_test(NAME ${name} COMMAND sh -c "${cmd}" WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(${name} PROPERTIES FIXTURES_REQUIRED ${fixture} PASS_REGULAR_EXPRESSION "${regex}")
endmacro()
# They share the default run's database, which takes one writer at a time (train, validate
# and rollout write to it): they take turns, so that -j2 never runs two of them at once.
function(learn_test name cmd regex)
  fixture_test(run_db ${name} "${cmd}" "${regex}")
  set_tests_properties(${name} PROPERTIES RESOURCE_LOCK run_default_db)
endfunction()
learn_test(cli_learn_evaluation_stored
  "sqlite3 run_default.db \"SELECT COUNT(*) FROM evaluation WHERE study = 'grid_search' AND selected = 1; SELECT COUNT(*) FROM dataset WHERE kept = 1; SELECT COUNT(*) > 0 FROM model\" | tr '\\\\n' ' '"
  "6 12 1")
learn_test(cli_predict_json "${GSB} predict --model gaitsweep.model --ks 0.6 --kt 0.8 --json --score"
  "\"in_range\":true.*\"max_violation\".*\"p\":\\\\[")
learn_test(cli_predict_trajectory
  "${GSB} predict --model gaitsweep.model --ks 0.6 --kt 0.8 --trajectory predicted.csv >/dev/null && head -c 60 predicted.csv"
  "^t_s,phase,")
learn_test(cli_predict_warns_outside "${GSB} predict --model gaitsweep.model --ks 1.3 --kt 0.8 2>&1 >/dev/null"
  "warning: .*outside the trained range ks \\\\[0, 1.2\\\\]")
learn_test(cli_predict_strict_refuses
  "${GSB} predict --model gaitsweep.model --ks 1.3 --kt 0.8 --strict 2>&1; echo exit=$?"
  "--strict refuses.*exit=2")
learn_test(cli_predict_corrupt_model
  "head -c 300 gaitsweep.model > truncated.model; ${GSB} predict --model truncated.model --ks 0.5 --kt 0.8 2>&1; echo exit=$?"
  "model file 'truncated.model': .*exit=2")
learn_test(cli_train_knn
  "${GSB} train --db run_default.db --learner knn --neighbors 3 --weights uniform --out knn.model --json && ${GSB} predict --model knn.model --ks 0.4 --kt 0.79 --json"
  "\"learner\":\"knn\".*\"spec\":\"knn neighbors=3 weights=uniform\".*\"in_range\":true")
learn_test(cli_train_bad_hyperparameter
  "${GSB} train --db run_default.db --learner nusvr --nu 1.5 --out x.model 2>&1; echo exit=$?"
  "nu = 1.5 \\\\(allowed: \\\\(0, 1\\\\]\\\\).*exit=2")
learn_test(cli_export "${GSB} export --db run_default.db --out exported.model --json"
  "\"train_samples\":12.*\"z_dim\":174")
set_tests_properties(cli_predict_corrupt_model PROPERTIES DEPENDS cli_predict_json)
# The validation's rows, and single rollouts from the database and from the model.
learn_test(cli_validation_stored
  "sqlite3 run_default.db \"SELECT COUNT(*), SUM(walked) FROM rollout WHERE source = 'optimal'; SELECT COUNT(DISTINCT learner) FROM rollout WHERE source = 'predicted'; SELECT COUNT(*) FROM rollout_summary\" | tr '\\\\n' ' '"
  "^12\\|12 6 7 $")
learn_test(cli_status_rollouts "${GSB} status --db run_default.db --json"
  "\"rollouts_done\":34,\"rollouts_failed\":0,\"rollouts_leased\":0,\"rollouts_pending\":0,\"rollouts_total\":34")
learn_test(cli_rollout_optimal_json "${GSB} rollout --db run_default.db --ks 0.4 --kt 0.79 --steps 4 --json --log rollout.csv && head -c 40 rollout.csv"
  "\"cause\":null.*\"dynamics_evaluations\":[1-9][0-9]+.*\"integrator_steps\":[1-9][0-9]+.*\"source\":\"optimal\",\"steps\":4.*\"walked\":true.*t_s,step,q_plan_")
learn_test(cli_rollout_predicted_json "${GSB} rollout --model gaitsweep.model --ks 0.6 --kt 0.8 --steps 2 --json; echo exit=$?"
  "\"learner\":\"[a-z]+\".*\"source\":\"predicted\".*exit=[03]")
learn_test(cli_rollout_off_grid_refused "${GSB} rollout --db run_default.db --ks 0.5 --kt 0.8 2>&1; echo exit=$?"
  "\\\\(0.5, 0.8\\\\) is not a grid point .* nearest grid point with a converged result is \\\\(0.4, 0.79\\\\).*exit=2")
learn_test(cli_rollout_needs_one_source "${GSB} rollout --ks 0.5 --kt 0.8 2>&1; echo exit=$?"
  "give exactly one of --db and --model.*exit=2")
learn_test(cli_validate_resumes_adding_nothing "${GSB} validate --db run_default.db --workers 1 --optimal-only --json"
  "\"outcome\":\"complete\",\"planned\":{\"added\":0,\"cross_validation\":0,\"off_grid\":0,\"optimal\":12}")
set_tests_properties(cli_validate_resumes_adding_nothing PROPERTIES DEPENDS "cli_validation_stored;cli_status_rollouts")
add_test(NAME cli_bad_input COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_bad_input.sh ${GSB} ${CMAKE_CURRENT_BINARY_DIR}/gaitsweep.model
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(cli_bad_input PROPERTIES FIXTURES_REQUIRED run_db ENVIRONMENT "GAITSWEEP_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
                     PASS_REGULAR_EXPRESSION "all bad input refused")
gaitsweep_add_test(test_pipeline SOURCES test_pipeline.cpp DEPS gaitsweep::pipeline)
gaitsweep_add_test(test_seeding SOURCES test_seeding.cpp DEPS gaitsweep::pipeline gaitsweep::store)
add_test(NAME cli_coordinator_learns
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/coordinator_learns.sh $<TARGET_FILE:gaitsweep> ${PROJECT_SOURCE_DIR}/configs/default.toml
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(cli_coordinator_learns PROPERTIES TIMEOUT 300
                     PASS_REGULAR_EXPRESSION "coordinator exit=0.*validation complete: 12 rollouts done, 12 walked, 0 failed.*optimal walked\\|12\\|12.*\"in_range\":true")
gaitsweep_add_test(test_rollout SOURCES test_rollout.cpp DEPS gaitsweep::sim gaitsweep::gait)
gaitsweep_use_simbody(test_rollout)
gaitsweep_add_test(test_simulator SOURCES test_simulator.cpp DEPS gaitsweep::sim gaitsweep::model)
gaitsweep_use_simbody(test_simulator)

# Embedding: the installed package from a separate project, and the Python module.
add_test(NAME embed_install_find_package
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/embed_install.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/gaitsweep.model ${CMAKE_CURRENT_BINARY_DIR}/embed)
set_tests_properties(embed_install_find_package PROPERTIES FIXTURES_REQUIRED run_db TIMEOUT 600
                     PASS_REGULAR_EXPRESSION "predictions identical: 192 parameters.*success cost.*planner: 2 blended switches.*installed python module: same 192 parameters.*installed solve: success")
if(GAITSWEEP_BUILD_PYTHON)
  add_test(NAME python_module COMMAND ${GAITSWEEP_PYTHON} -m unittest -v test_gaitsweep_module
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python_module PROPERTIES FIXTURES_REQUIRED run_db TIMEOUT 300
                       ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;GAITSWEEP_MODEL=${CMAKE_CURRENT_BINARY_DIR}/gaitsweep.model;GAITSWEEP_CLI=$<TARGET_FILE:gaitsweep>;PYTHONDONTWRITEBYTECODE=1")
endif()
learn_test(cli_predict_polish_json "${GSB} predict --model gaitsweep.model --ks 0.5 --kt 0.7 --polish --score --json"
  "\"cost\".*\"fell_back\":false.*\"max_violation_dense\".*\"polish_iterations\":[1-9].*\"polish_seconds\".*\"polished\":true")
learn_test(cli_predict_polish_fails_with_exit_3
  "${GSB} predict --model gaitsweep.model --ks 0.5 --kt 0.7 --polish --polish-iterations 1 --no-second-try --json; echo exit=$?"
  "\"polish_method\":\"ipopt\".*\"polish_sqp_stop\":\"max_iterations\",\"polish_status\":\"max_iterations\".*\"polished\":false.*exit=3")
# The velocity model's polish is the SQP's (auto); Ipopt's on request; a method that is none of them is refused.
learn_test(cli_predict_polish_sqp
  "${GSB} predict --model gaitsweep.model --ks 0.5 --kt 0.7 --polish --json"
  "\"polish_method\":\"sqp\",\"polish_seconds\".*\"polish_status\":\"success\".*\"polished\":true")
learn_test(cli_predict_polish_ipopt
  "${GSB} predict --model gaitsweep.model --ks 0.5 --kt 0.7 --polish --polish-method ipopt"
  "polish: success by ipopt in [0-9]+ iterations")
learn_test(cli_predict_polish_method_bad
  "${GSB} predict --model gaitsweep.model --ks 0.5 --kt 0.7 --polish --polish-method newton 2>&1; echo exit=$?"
  "--polish-method: newton not in \\\\{auto,sqp,ipopt\\\\}.*exit=2")
# An SQP polish whose cost rose far above the prediction's is polished by Ipopt too, the cheaper kept.
add_test(NAME cli_predict_polish_cost_rise COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/predict_cost_rise.sh ${GSB} gaitsweep.model
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(cli_predict_polish_cost_rise PROPERTIES FIXTURES_REQUIRED run_db RESOURCE_LOCK run_default_db
                     PASS_REGULAR_EXPRESSION "the cheaper polish kept")
learn_test(cli_predict_fallback_needs_polish
  "${GSB} predict --model gaitsweep.model --ks 0.5 --kt 0.7 --fallback 2>&1; echo exit=$?" "--fallback needs --polish.*exit=2")

# Walks: the planner's blend (eq. 10), its inverse dynamics, and Simbody walking the walk.
gaitsweep_add_test(test_walk SOURCES test_walk.cpp DEPS gaitsweep::plan gaitsweep::sim gaitsweep::gait)
gaitsweep_use_simbody(test_walk)

# `walk` on a model trained here: a sweep of a 5 × 4 grid (strides 0.2–1.0 m, step times
# 0.55–0.9 s) and its best learner, then sequences of steps across it walked in Simbody.
add_test(NAME cli_walk_sweep
         COMMAND sh -c "rm -f walk.db* walk.model; ${GSB} run --config ${CMAKE_CURRENT_SOURCE_DIR}/walk_grid.toml --db walk.db --model walk.model --no-validate"
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(cli_walk_sweep PROPERTIES FIXTURES_SETUP walk_model TIMEOUT 900
                     PASS_REGULAR_EXPRESSION "sweep complete: 60 tasks done, 0 failed.*written to walk.model")
set(WALK_RANGE "0.2,0.9;0.4,0.9;0.6,0.8;0.8,0.7;1.0,0.6;1.0,0.55;1.0,0.55;0.8,0.6;0.6,0.7;0.4,0.8;0.2,0.9;0.2,0.9;0.4,0.8;0.6,0.7;0.8,0.6;0.8,0.6;0.6,0.7;0.4,0.8;0.2,0.9;0.2,0.9")
function(walk_test name cmd regex)
  fixture_test(walk_model ${name} "${cmd}" "${regex}")
endfunction()
# 20 steps spanning the range and back (|Δk_s| ≤ 0.2 m, |Δk_t| ≤ 0.1 s per step), every switch
# blended: all walk; the log, the plot (a PNG) and the animation (SVG with SMIL) are written.
walk_test(cli_walk_range_walks
  "${GSB} walk --model walk.model --sequence '${WALK_RANGE}' --json --log walk.csv --plot walk.png --animate walk.svg && head -c 4 walk.png | od -An -c | tr -d ' ' && grep -c '<animate ' walk.svg && head -c 12 walk.csv"
  "\"blend\":true.*\"fell\":false.*\"per_step\":\\\\[{.*\"steps\":20.*\"walked\":true.*211PNG.*[0-9][0-9]+.*t_s,step,q_p")
# A jump the controller cannot follow (0.2 m in 0.9 s to 1.0 m in 0.55 s, not blended) falls
# within three steps of it, after three steps that walk; exit 3.
walk_test(cli_walk_jump_falls
  "${GSB} walk --model walk.model --no-blend --sequence '0.2,0.9;0.2,0.9;0.2,0.9;1.0,0.55;1.0,0.55;1.0,0.55'; echo exit=$?"
  "0 +0.200 +0.900 +walked.*1 +0.200 +0.900 +walked.*2 +0.200 +0.900 +walked.*FELL.*fell at [0-9.]+ s in step [345].*exit=3")
walk_test(cli_walk_constant_sequence_is_the_rollout
  "a=$(${GSB} walk --model walk.model --sequence '0.6,0.7;0.6,0.7;0.6,0.7' --json | grep -o '\"max_pitch_error\":[0-9.e-]*,\"max_slip\":[0-9.e-]*' | head -1); b=$(${GSB} rollout --model walk.model --ks 0.6 --kt 0.7 --steps 3 --json | grep -o '\"max_pitch_error\":[0-9.e-]*,\"max_slip\":[0-9.e-]*'); echo \"walk $a\"; echo \"rollout $b\"; [ -n \"$a\" ] && [ \"$a\" = \"$b\" ] && echo identical"
  "walk .*rollout .*identical")
walk_test(cli_walk_polish
  "${GSB} walk --model walk.model --sequence '0.5,0.75;0.5,0.75;0.7,0.7' --polish --json"
  "\"per_step\".*\"polish_status\":\"success\",\"polished\":true.*\"polish\":true.*\"walked\":true")
# Every switch solved as its own NLP: both transitions are optimized (converged at their
# collocation) and the walk walks.
walk_test(cli_walk_optimize_transitions
  "${GSB} walk --model walk.model --sequence '0.6,0.7;0.8,0.6;0.8,0.6;0.6,0.7' --optimize-transitions --json && ${GSB} walk --model walk.model --sequence '0.6,0.7;0.8,0.6' --optimize-transitions"
  "\"optimize_transitions\":true,\"per_step\":.*\"optimized\":true.*\"transition_status\":\"(success|dense_infeasible)\".*\"optimized\":false.*\"optimized\":true.*\"transition_status\".*\"transitions_optimized\":2,.*\"walked\":true.*switches optimized.*1 +0.800 +0.600 +opt +walked.*walked all 2 steps")
walk_test(cli_walk_warns_outside_the_range
  "${GSB} walk --model walk.model --sequence '0.2,0.9;0.1,0.9' 2>&1 >/dev/null; echo exit=$?"
  "warning: step 1 \\\\(ks 0.1 m, kt 0.9 s\\\\) is outside the trained range ks \\\\[0.2, 1\\\\], kt \\\\[0.55, 0.9\\\\]")
walk_test(cli_walk_strict_refuses
  "${GSB} walk --model walk.model --strict --sequence '0.2,0.9;0.1,0.9' 2>&1; echo exit=$?"
  "step 1 \\\\(ks 0.1 m, kt 0.9 s\\\\) is outside the trained range.*--strict refuses.*exit=2")
walk_test(cli_walk_bad_steps_refused
  "for s in '0.4;0.5,0.8' '0.4,0.8;0.4,0' '0.4,0.8;nan,0.8' '0.4,0.8;-0.2,0.8' '' '0.4,0.8;0.4,3'; do ${GSB} walk --model walk.model --sequence \"$s\" 2>&1; echo exit=$?; done"
  "step 0 is '0.4', not 'ks,kt'.*exit=2.*step 1 \\\\(ks 0.4 m, kt 0 s\\\\): the step time must be positive.*exit=2.*step 1 \\\\(ks nan m, kt 0.8 s\\\\): not a finite value.*exit=2.*step 1 \\\\(ks -0.2 m, kt 0.8 s\\\\): the stride must not be negative.*exit=2.*no step.*exit=2.*step 1 \\\\(ks 0.4 m, kt 3 s\\\\): outside the task space.*exit=2")
walk_test(cli_walk_from_file
  "printf 'ks,kt\\\\n0.4,0.8\\\\n# a comment\\\\n0.6,0.7\\\\n' > walk_steps.csv && ${GSB} walk --model walk.model --from-file walk_steps.csv --json && printf 'k_s,k_t\\\\n0.4,0.8\\\\n' > walk_bad.csv && ${GSB} walk --model walk.model --from-file walk_bad.csv; echo exit=$?; printf 'ks,kt\\\\n0.4,0.8\\\\n0.6\\\\n' > walk_bad.csv && ${GSB} walk --model walk.model --from-file walk_bad.csv; echo exit=$?"
  "\"steps\":2.*\"walked\":true.*line 1 must be the header 'ks,kt', not 'k_s,k_t'.*exit=2.*line 3 \\\\(step 1\\\\) is '0.6', not 'ks,kt'.*exit=2")
walk_test(cli_walk_usage_errors
  "${GSB} walk --model walk.model 2>&1; echo exit=$?; ${GSB} walk --model walk.model --sequence '0.4,0.8' --fallback 2>&1; echo exit=$?; ${GSB} walk --model walk.model --sequence '0.4,0.8' --optimize-transitions --no-blend 2>&1; echo exit=$?; ${GSB} walk --model walk.model --sequence '0.4,0.8' --plot /nonexistent/x.png 2>&1; echo exit=$?; ${GSB} walk --model walk.model --sequence \"$(yes '0.4,0.8' | head -1001 | paste -sd';')\" 2>&1; echo exit=$?"
  "exactly one of --sequence and --from-file.*exit=2.*--fallback needs --polish.*exit=2.*--optimize-transitions and --no-blend exclude each other.*exit=2.*cannot write '/nonexistent/x.png'.*exit=2.*1001 steps; at most 1000.*exit=2")

# What people look at: the report and the dashboard.
gaitsweep_add_test(test_report SOURCES test_report.cpp
                   DEPS gaitsweep::report gaitsweep::dashboard gaitsweep::store SQLite::SQLite3)
# The dashboard cannot write (a minute of polling leaves the file's bytes unchanged) and
# refuses bad input; unknown paths are 404.
add_test(NAME dashboard_read_only_and_bad_input
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/dashboard_cli.sh ${GSB} ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/dashboard_cli 60)
set_tests_properties(dashboard_read_only_and_bad_input PROPERTIES TIMEOUT 300 PASS_REGULAR_EXPRESSION "dashboard cli ok")
# A real browser (headless Chromium, Selenium): the dashboard of a live synthetic sweep and the
# report of the finished one; screenshots in dashboard_browser/shots.
add_test(NAME browser_dashboard_live_and_report
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/browser_pages.sh ${GSB} ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/dashboard_browser)
set_tests_properties(browser_dashboard_live_and_report PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77
                     PASS_REGULAR_EXPRESSION "browser pages ok")
# The report of the default run (every stage ran), checked in the browser: every chart drawn.
# Selenium is Debian's (python3-selenium), so the system Python runs the check.
find_program(GAITSWEEP_SYSTEM_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT GAITSWEEP_SYSTEM_PYTHON)
  set(GAITSWEEP_SYSTEM_PYTHON python3)
endif()
add_test(NAME browser_report_default_run
         COMMAND sh -c "${GSB} report --db run_default.db --out report_default --json && ${GAITSWEEP_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/browser/check_page.py report file://${CMAKE_CURRENT_BINARY_DIR}/report_default/index.html --shots report_default_shots --expect-text \"#section-zmp_tracking=Logged rollouts\" \"#section-rollouts=Success rate per source\""
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(browser_report_default_run PROPERTIES FIXTURES_REQUIRED run_db SKIP_RETURN_CODE 77 TIMEOUT 300)

# Adaptive sampling: keys, candidates, criteria and rounds on a synthetic sweep database.
gaitsweep_add_test(test_adaptive SOURCES test_adaptive.cpp DEPS gaitsweep::adaptive gaitsweep::pipeline gaitsweep::report)
# A coordinator killed in round 2 finishes the rounds on resume, with no point twice.
add_test(NAME adaptive_resume_after_a_kill
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/adaptive_resume.sh $<TARGET_FILE:gaitsweep> ${PROJECT_SOURCE_DIR}/configs/default.toml
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(adaptive_resume_after_a_kill PROPERTIES TIMEOUT 600 FIXTURES_SETUP adaptive_db PASS_REGULAR_EXPRESSION
  "killed in round 2: yes.*resume exit=0.*rounds: 1:2:- 2:2:- 3:2:- 4:0:rounds.*points: 12 grid, 6 adaptive.*duplicate points: 0.*points without exactly one optimize and one refine: 0.*tasks not done: 0.*tasks with more than one counted result: 0.*\"adaptive_ended\":true.*evaluate exit=0.*density rows: [1-9]")
# Its report in the browser: the rounds' section, and the point maps of scattered points drawn.
add_test(NAME browser_report_adaptive
         COMMAND sh -c "${GSB} report --db adaptive_resume.db --out report_adaptive --json && ${GAITSWEEP_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/browser/check_page.py report file://${CMAKE_CURRENT_BINARY_DIR}/report_adaptive/index.html --shots report_adaptive_shots --expect-text \"#section-adaptive=Rounds\" \"#section-adaptive=ended: rounds\""
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(browser_report_adaptive PROPERTIES FIXTURES_REQUIRED adaptive_db SKIP_RETURN_CODE 77 TIMEOUT 300)
# Neighbour seeding survives a killed `run` in the middle of its first round.
add_test(NAME seeding_resume_after_a_kill
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/seeding_resume.sh $<TARGET_FILE:gaitsweep> ${PROJECT_SOURCE_DIR}/configs/default.toml
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(seeding_resume_after_a_kill PROPERTIES TIMEOUT 600 PASS_REGULAR_EXPRESSION
  "killed in round 1: yes.*resume exit=0.*seeding round(s ended after round 1| 2).*round 1 tasks: [0-9]+ before the kill, [0-9]+ after: same.*tasks not done: 0.*tasks with more than one counted result: 0.*worse than the grid: 0")
# Neighbour seeding rounds served by a standalone coordinator to a remote worker.
add_test(NAME cli_coordinator_seeding
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/coordinator_seeding.sh $<TARGET_FILE:gaitsweep> ${PROJECT_SOURCE_DIR}/configs/default.toml
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(cli_coordinator_seeding PROPERTIES TIMEOUT 400 PASS_REGULAR_EXPRESSION
  "shut down \\(sweep complete\\).*worker exit=0.*coordinator exit=0.*seeding round 1: [0-9]+ refine tasks from the best of [0-9]+ points.*seeding rounds ended after round [12]: .*seeded not done\\|0.*seeded tasks\\|some.*own warm starts\\|0.*worse than the grid\\|0")
# The same rounds served by a standalone coordinator to a remote worker.
add_test(NAME cli_coordinator_adaptive
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/coordinator_adaptive.sh $<TARGET_FILE:gaitsweep> ${PROJECT_SOURCE_DIR}/configs/default.toml
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(cli_coordinator_adaptive PROPERTIES TIMEOUT 300 PASS_REGULAR_EXPRESSION
  "shut down \\(sweep complete\\); 32 result\\(s\\) sent.*worker exit=0.*coordinator exit=0.*adaptive rounds ended after round 2: rounds.*adaptive points\\|4")
