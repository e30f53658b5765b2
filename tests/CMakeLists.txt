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
