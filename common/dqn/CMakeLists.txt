add_library(railsan_dqn replay.cpp encoder.cpp learner.cpp dqn_policy.cpp)
target_include_directories(railsan_dqn PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(railsan_dqn PUBLIC railsan_nn railsan_sim railsan_policy PRIVATE railsan_protocol OpenCV::imgproc railsan_warnings)
