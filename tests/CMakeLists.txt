find_package(GTest REQUIRED)
include(GoogleTest)

# One test program per part of common/, plus the command-line tests that run the real binary.
function(railsan_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest_main railsan_warnings)
  target_compile_definitions(${name} PRIVATE RAILSAN_SOURCE_DATA_DIR="${RAILSAN_DATA_DIR}"
                             RAILSAN_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

railsan_test(sim_test sim_rules_test.cpp sim_episode_test.cpp)
target_link_libraries(sim_test PRIVATE railsan_sim railsan_mapio)
railsan_test(mapio_test mapio_test.cpp)
target_link_libraries(mapio_test PRIVATE railsan_mapio OpenCV::imgcodecs GTest::gmock)
railsan_test(config_test config_test.cpp)
target_link_libraries(config_test PRIVATE railsan_config GTest::gmock)
railsan_test(runlog_test runlog_test.cpp)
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
# Real railsan-server / railsan-agent processes over DDS: one at a time, so that their /dev/shm
# checks and timings are not disturbed by other tests.
add_executable(dds_runtime_test dds_runtime_test.cpp)
target_link_libraries(dds_runtime_test PRIVATE GTest::gtest_main railsan_dds railsan_protocol railsan_mapio
                      nlohmann_json::nlohmann_json railsan_warnings)
target_compile_definitions(dds_runtime_test PRIVATE RAILSAN_SOURCE_DATA_DIR="${RAILSAN_DATA_DIR}"
                           RAILSAN_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
add_dependencies(dds_runtime_test railsan railsan-server railsan-agent)
gtest_discover_tests(dds_runtime_test DISCOVERY_TIMEOUT 60 PROPERTIES RUN_SERIAL TRUE TIMEOUT 180)
railsan_test(protocol_test protocol_test.cpp)
target_link_libraries(protocol_test PRIVATE railsan_protocol)
railsan_test(lockstep_test lockstep_test.cpp)
target_link_libraries(lockstep_test PRIVATE railsan_server_core)
railsan_test(nn_test nn_test.cpp)
target_link_libraries(nn_test PRIVATE railsan_nn)
railsan_test(dqn_test dqn_test.cpp)
target_link_libraries(dqn_test PRIVATE railsan_dqn railsan_protocol)
railsan_test(learning_test learning_test.cpp)
target_link_libraries(learning_test PRIVATE railsan_runner railsan_dqn)

railsan_test(checkpoint_test checkpoint_test.cpp)
target_link_libraries(checkpoint_test PRIVATE railsan_checkpoint railsan_protocol)

# railsan train / eval / team over real processes (serial, like the DDS runtime tests).
add_executable(train_test train_test.cpp)
target_link_libraries(train_test PRIVATE GTest::gtest_main railsan_dds nlohmann_json::nlohmann_json railsan_warnings)
target_compile_definitions(train_test PRIVATE RAILSAN_SOURCE_DATA_DIR="${RAILSAN_DATA_DIR}"
                           RAILSAN_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
add_dependencies(train_test railsan railsan-server railsan-agent)
gtest_discover_tests(train_test DISCOVERY_TIMEOUT 60 PROPERTIES RUN_SERIAL TRUE TIMEOUT 300)

# railsan experiment over real processes (serial, like the DDS runtime tests).
add_executable(experiment_test experiment_test.cpp)
target_link_libraries(experiment_test PRIVATE GTest::gtest_main railsan_dds nlohmann_json::nlohmann_json OpenCV::imgcodecs railsan_warnings)
target_compile_definitions(experiment_test PRIVATE RAILSAN_SOURCE_DATA_DIR="${RAILSAN_DATA_DIR}"
                           RAILSAN_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
add_dependencies(experiment_test railsan railsan-server railsan-agent)
gtest_discover_tests(experiment_test DISCOVERY_TIMEOUT 60 PROPERTIES RUN_SERIAL TRUE TIMEOUT 300)
railsan_test(wifi_test wifi_test.cpp)
target_link_libraries(wifi_test PRIVATE railsan_wifi)

# railsan-wifi into a real railsan-server over DDS (serial, like the DDS runtime tests).
add_executable(wifi_e2e_test wifi_e2e_test.cpp)
target_link_libraries(wifi_e2e_test PRIVATE GTest::gtest_main railsan_dds railsan_wifi railsan_mapio nlohmann_json::nlohmann_json
                      railsan_warnings)
target_compile_definitions(wifi_e2e_test PRIVATE RAILSAN_SOURCE_DATA_DIR="${RAILSAN_DATA_DIR}"
                           RAILSAN_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
add_dependencies(wifi_e2e_test railsan-wifi railsan-server railsan-agent)
gtest_discover_tests(wifi_e2e_test DISCOVERY_TIMEOUT 60 PROPERTIES RUN_SERIAL TRUE TIMEOUT 300)
