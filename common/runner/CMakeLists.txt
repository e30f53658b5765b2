# Two libraries: railsan_recorder writes a run folder (railsan-server needs only this one) and
# railsan_runner plays runs in one process with any registered policy, the learner included.
add_library(railsan_recorder recorder.cpp summary.cpp)
target_include_directories(railsan_recorder PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(railsan_recorder PUBLIC railsan_sim railsan_runlog nlohmann_json::nlohmann_json
                      PRIVATE railsan_render railsan_config railsan_warnings)

add_library(railsan_runner in_process.cpp policies.cpp)
target_include_directories(railsan_runner PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(railsan_runner PUBLIC railsan_recorder railsan_policy PRIVATE railsan_dqn railsan_protocol railsan_warnings)
