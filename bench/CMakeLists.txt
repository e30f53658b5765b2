find_package(benchmark REQUIRED)
add_executable(railsan-bench-sim sim_step_bench.cpp)
target_compile_definitions(railsan-bench-sim PRIVATE RAILSAN_SOURCE_DATA_DIR="${RAILSAN_DATA_DIR}")
target_link_libraries(railsan-bench-sim PRIVATE railsan_sim railsan_mapio benchmark::benchmark railsan_warnings)

add_executable(railsan-bench-nn nn_bench.cpp)
target_compile_definitions(railsan-bench-nn PRIVATE RAILSAN_SOURCE_DATA_DIR="${RAILSAN_DATA_DIR}")
target_link_libraries(railsan-bench-nn PRIVATE railsan_nn railsan_dqn railsan_mapio railsan_app benchmark::benchmark railsan_warnings)

add_executable(railsan-bench-wake wake_bench.cpp)
target_link_libraries(railsan-bench-wake PRIVATE railsan_warnings)
