add_library(railsan_policy policy.cpp greedy_policy.cpp lookahead_policy.cpp planner_policy.cpp sweep_policy.cpp)
target_include_directories(railsan_policy PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(railsan_policy PUBLIC railsan_sim railsan_grid PRIVATE railsan_warnings)
