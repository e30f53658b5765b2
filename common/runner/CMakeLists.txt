add_library(railsan_runner in_process.cpp recorder.cpp)
target_include_directories(railsan_runner PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(railsan_runner PUBLIC railsan_sim railsan_runlog railsan_policy
                      PRIVATE railsan_dqn railsan_protocol railsan_render railsan_config railsan_warnings)
