find_package(GTest REQUIRED)
include(GoogleTest)

# One test program per part of common/, plus the command-line tests that run the real binary.
function(railsan_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest_main railsan_warnings)
  target_compile_definitions(${name} PRIVATE RAILSAN_SOURCE_DATA_DIR="${RAILSAN_DATA_DIR}"
                             RAILSAN_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
endfunction()

# Tests that start real railsan processes over DDS: one at a time (RUN_SERIAL), so that their
# /dev/shm checks and timings are not disturbed by other tests; built after the binaries they start.
# Labelled `process` (the in-process ones above `unit`): tests/sanitize.sh picks by label.
# RAILSAN_SKIP_TEST_PROGRAMS: process-test programs not built by default and not registered with
# ctest (tests/sanitize.sh's sample run names those it runs no test of; the target stays, for
# `cmake --build --target`).
set(RAILSAN_SKIP_TEST_PROGRAMS "" CACHE STRING "process-test programs to leave out of the default build and of ctest")
function(railsan_process_test name timeout)
  if(name IN_LIST RAILSAN_SKIP_TEST_PROGRAMS)
    add_executable(${name} EXCLUDE_FROM_ALL ${name}.cpp)
  else()
    add_executable(${name} ${name}.cpp)
  endif()
  target_link_libraries(${name} PRIVATE GTest::gtest_main railsan_dds nlohmann_json::nlohmann_json railsan_warnings)
  target_compile_definitions(${name} PRIVATE RAILSAN_SOURCE_DATA_DIR="${RAILSAN_DATA_DIR}"
                             RAILSAN_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  add_dependencies(${name} railsan railsan-server railsan-agent railsan-wifi)
  # Sanitized binaries run about 5 times slower, and the tests' own waits scale by
  # RAILSAN_TEST_TIME_SCALE (tests/sanitize.sh sets 5): ctest's limit scales alike, so that a test
  # stuck on a wait fails with its own message instead of being killed without one.
  if(RAILSAN_SANITIZE)
    math(EXPR timeout "${timeout} * 5")
  endif()
  if(NOT name IN_LIST RAILSAN_SKIP_TEST_PROGRAMS)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES RUN_SERIAL TRUE TIMEOUT ${timeout} LABELS process)
  endif()
endfunction()

railsan_test(env_test env_test.cpp)
target_link_libraries(env_test PRIVATE railsan_env)
railsan_test(stats_test stats_test.cpp)
target_link_libraries(stats_test PRIVATE railsan_base)
railsan_test(process_test process_test.cpp)
target_link_libraries(process_test PRIVATE railsan_app)
railsan_test(sim_test sim_rules_test.cpp sim_episode_test.cpp sim_snapshot_test.cpp sim_crowd_test.cpp)
target_link_libraries(sim_test PRIVATE railsan_sim railsan_mapio)
railsan_test(mapio_test mapio_test.cpp)
target_link_libraries(mapio_test PRIVATE railsan_mapio OpenCV::imgcodecs GTest::gmock)
railsan_test(config_test config_test.cpp)
target_link_libraries(config_test PRIVATE railsan_config GTest::gmock)
railsan_test(runlog_test runlog_test.cpp runlog_read_test.cpp)
target_link_libraries(runlog_test PRIVATE railsan_runlog GTest::gmock)
railsan_test(policy_test policy_test.cpp)
target_link_libraries(policy_test PRIVATE railsan_policy)
railsan_test(planner_test planner_test.cpp)
target_link_libraries(planner_test PRIVATE railsan_policy railsan_mapio)
railsan_test(render_test render_test.cpp)
target_link_libraries(render_test PRIVATE railsan_render OpenCV::imgcodecs)
railsan_test(calibration_test calibration_test.cpp)
target_link_libraries(calibration_test PRIVATE railsan_runner railsan_mapio)
railsan_test(cli_test cli_test.cpp)
target_link_libraries(cli_test PRIVATE nlohmann_json::nlohmann_json OpenCV::imgcodecs)
add_dependencies(cli_test railsan)
# Real railsan-server / railsan-agent processes over DDS.
railsan_process_test(dds_runtime_test 180)
# `railsan run`'s options as its real children get them.
railsan_process_test(run_children_test 120)
target_link_libraries(dds_runtime_test PRIVATE railsan_protocol railsan_mapio)
railsan_process_test(policy_conformance_test 300)
target_link_libraries(policy_conformance_test PRIVATE railsan_runner railsan_dqn railsan_mapio)
railsan_test(agent_guard_test agent_guard_test.cpp)
target_link_libraries(agent_guard_test PRIVATE railsan_dds)
railsan_test(topics_test topics_test.cpp)
target_link_libraries(topics_test PRIVATE railsan_dds)
railsan_test(domain_probe_test domain_probe_test.cpp)
target_link_libraries(domain_probe_test PRIVATE railsan_dds)
# Whose files in /dev/shm are whose, beside processes that are not the test's.
railsan_process_test(shm_ownership_test 120)
railsan_process_test(ros2_bridge_test 180)
target_link_libraries(ros2_bridge_test PRIVATE railsan_ros2_idl railsan_runlog OpenCV::imgcodecs fmt::fmt)
railsan_test(protocol_test protocol_test.cpp)
target_link_libraries(protocol_test PRIVATE railsan_protocol)
railsan_test(wire_types_test wire_types_test.cpp)
target_link_libraries(wire_types_test PRIVATE railsan_idl railsan_protocol)
railsan_test(wire_mapping_test wire_mapping_test.cpp)
target_link_libraries(wire_mapping_test PRIVATE railsan_wire)
railsan_test(ros2_grid_test ros2_grid_test.cpp)
target_link_libraries(ros2_grid_test PRIVATE railsan_ros2_grid railsan_mapio)
railsan_test(team_file_test team_file_test.cpp)
target_link_libraries(team_file_test PRIVATE railsan_team_file GTest::gmock)
railsan_test(agent_core_test agent_core_test.cpp)
target_link_libraries(agent_core_test PRIVATE railsan_agent_core)
# Each process's options: declared once, written back into the same options, as the launcher starts them.
railsan_test(options_test options_test.cpp ${PROJECT_SOURCE_DIR}/tools/railsan/children.cpp)
target_link_libraries(options_test PRIVATE railsan_server_options railsan_agent_options railsan_wifi_options railsan_dashboard_options railsan_app railsan_sim CLI11::CLI11 fmt::fmt)
target_include_directories(options_test PRIVATE ${PROJECT_SOURCE_DIR}/tools/railsan)
railsan_test(lockstep_test lockstep_test.cpp)
target_link_libraries(lockstep_test PRIVATE railsan_lockstep)
railsan_test(server_core_test server_core_test.cpp)
target_link_libraries(server_core_test PRIVATE railsan_server_core)
railsan_test(nn_test nn_test.cpp gemm_test.cpp)
target_link_libraries(nn_test PRIVATE railsan_nn)
railsan_test(dqn_test dqn_test.cpp)
target_link_libraries(dqn_test PRIVATE railsan_dqn railsan_protocol)
railsan_test(learner_options_test learner_options_test.cpp)
target_link_libraries(learner_options_test PRIVATE railsan_dqn railsan_protocol)
railsan_test(learning_test learning_test.cpp)
target_link_libraries(learning_test PRIVATE railsan_runner railsan_dqn)

railsan_test(checkpoint_test checkpoint_test.cpp)
target_link_libraries(checkpoint_test PRIVATE railsan_checkpoint railsan_protocol railsan_checkpoint_framing railsan_checkpoint_pb)
railsan_test(recorder_test recorder_test.cpp)
target_link_libraries(recorder_test PRIVATE railsan_recorder railsan_protocol)
railsan_test(server_state_test server_state_test.cpp)
target_link_libraries(server_state_test PRIVATE railsan_server_state railsan_checkpoint_framing railsan_checkpoint_pb
                      railsan_protocol)

# railsan train / eval / team over real processes.
railsan_process_test(train_test 300)

# railsan experiment over real processes.
railsan_process_test(experiment_test 300)
target_link_libraries(experiment_test PRIVATE OpenCV::imgcodecs)
railsan_test(wifi_test wifi_test.cpp)
target_link_libraries(wifi_test PRIVATE railsan_wifi)
railsan_test(crowd_sim_test crowd_sim_test.cpp)
target_link_libraries(crowd_sim_test PRIVATE railsan_crowd_sim railsan_mapio)

# railsan-wifi into a real railsan-server over DDS.
railsan_process_test(wifi_e2e_test 300)
target_link_libraries(wifi_e2e_test PRIVATE railsan_wifi railsan_mapio)
# Hostile recordings against the real railsan-wifi: the reduced set here, the full set with
# RAILSAN_HOSTILE_FULL=1 (tests/hostile_wifi/run.sh). RAILSAN_WIFI_BIN may name another
# railsan-wifi to check (the one before a fix, say).
# It starts railsan-wifi only, so it waits for that binary alone.
add_executable(wifi_hostile_test wifi_hostile_test.cpp)
target_link_libraries(wifi_hostile_test PRIVATE GTest::gtest_main railsan_dds nlohmann_json::nlohmann_json railsan_warnings)
target_compile_definitions(wifi_hostile_test PRIVATE RAILSAN_SOURCE_DATA_DIR="${RAILSAN_DATA_DIR}"
                           RAILSAN_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
add_dependencies(wifi_hostile_test railsan-wifi)
gtest_discover_tests(wifi_hostile_test DISCOVERY_TIMEOUT 60 PROPERTIES RUN_SERIAL TRUE TIMEOUT 600 LABELS process)

# DDS-Security over real processes: a PKI from deploy/security/make-pki.sh, outsiders, an agent
# passing for another, tampered files.
railsan_process_test(security_test 300)

# Sanitizer builds only: the deliberate faults tests/sanitize.sh checks its reports with.
if(RAILSAN_SANITIZE)
  add_executable(sanitize_canary sanitize_canary.cpp)
endif()
# The rogue suite: a hostile participant built only from idl/ and Fast DDS (tests/rogue/rogue.cpp).
add_executable(railsan-rogue rogue/rogue.cpp)
target_link_libraries(railsan-rogue PRIVATE railsan_idl CLI11::CLI11)
railsan_process_test(rogue_test 600)
add_dependencies(rogue_test railsan-rogue)

# Seeded runs of every non-learning policy in both runtimes against the recording made before
# issue 17's restructuring (tests/behaviour/): results are lockstep, so load does not change them.
# Not in the sanitizer build: the same code, 21 runs under ASan would add minutes and prove nothing new.
if(NOT RAILSAN_SANITIZE)
  add_test(NAME BehaviourUnchanged COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/behaviour/check.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})
  set_tests_properties(BehaviourUnchanged PROPERTIES TIMEOUT 900)
endif()

# The figures: the C++ side's two paths (matplotlib script, OpenCV fallback), and the script on
# hand-made run and experiment folders, run by Debian's python3 (where python3-matplotlib is);
# skipped (77) without matplotlib.
railsan_test(figures_test figures_test.cpp)
target_link_libraries(figures_test PRIVATE railsan_figures railsan_runlog OpenCV::imgcodecs)
find_program(RAILSAN_DEBIAN_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT RAILSAN_DEBIAN_PYTHON)
  find_program(RAILSAN_DEBIAN_PYTHON python3)
endif()
if(RAILSAN_DEBIAN_PYTHON)
  add_test(NAME PlotScript COMMAND ${RAILSAN_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/plot/test_railsan_plot.py
           ${CMAKE_BINARY_DIR}/share/railsan/railsan_plot.py)
  set_tests_properties(PlotScript PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
endif()

# Small rooms (docs/architecture.md): no function over 80 lines, no process source file over 500.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME CodeSizes COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/sizes/check.py
           --files-in server agent tools -- server agent tools common
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endif()
# The station generator, its writer, and `railsan map generate` (the real binary).
railsan_test(mapgen_test mapgen_test.cpp)
target_link_libraries(mapgen_test PRIVATE railsan_mapgen railsan_mapio yaml-cpp nlohmann_json::nlohmann_json GTest::gmock)
add_dependencies(mapgen_test railsan)
# railsan-dashboard beside a real run, with cpp-httplib's client.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
railsan_process_test(dashboard_test 120)
target_link_libraries(dashboard_test PRIVATE PkgConfig::HTTPLIB)
add_dependencies(dashboard_test railsan-dashboard)
railsan_test(dashboard_state_test dashboard_state_test.cpp)
target_link_libraries(dashboard_state_test PRIVATE railsan_dashboard_state)
# The dashboard's page in Debian's chromium (headless, over the DevTools protocol) during a real run.
railsan_process_test(dashboard_browser_test 180)
target_link_libraries(dashboard_browser_test PRIVATE OpenCV::imgcodecs)
add_dependencies(dashboard_browser_test railsan-dashboard)

# The `railsan` Python module (python/, docs/python.md) through Debian's python3 and pytest, one ctest
# test per file so that -j2 spreads them; skipped (77) where pytest or the module is missing.
if(TARGET railsan_python)
  file(GLOB RAILSAN_PYTHON_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py)
  foreach(test_file ${RAILSAN_PYTHON_TESTS})
    get_filename_component(stem ${test_file} NAME_WE)
    add_test(NAME Python.${stem}
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/python/run.sh ${Python_EXECUTABLE} ${test_file}
             WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/python)
    set_tests_properties(Python.${stem} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 LABELS python
                         ENVIRONMENT "PYTHONPATH=${RAILSAN_PYTHON_DIR};RAILSAN_BIN_DIR=${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  endforeach()
  # The equivalence with `railsan eval` starts real processes over DDS: one at a time with the others.
  set_tests_properties(Python.test_equivalence PROPERTIES RUN_SERIAL TRUE)
endif()
