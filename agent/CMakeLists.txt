# The robot's protocol and lifecycle, free of DDS (unit-tested in tests/agent_core_test.cpp).
add_library(railsan_agent_core agent_core.cpp)
target_include_directories(railsan_agent_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(railsan_agent_core PUBLIC railsan_policy railsan_protocol railsan_sim PRIVATE fmt::fmt
                      spdlog::spdlog railsan_warnings)

# Its options, declared once: railsan-agent parses them, `railsan run` writes them (to_argv).
add_library(railsan_agent_options agent_options.cpp)
target_include_directories(railsan_agent_options PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(railsan_agent_options PRIVATE railsan_app railsan_runner railsan_dqn CLI11::CLI11 fmt::fmt railsan_warnings)

add_executable(railsan-agent main.cpp agent_app.cpp robot_learner.cpp)
target_link_libraries(railsan-agent PRIVATE railsan_agent_options railsan_agent_core railsan_checkpoint railsan_dqn railsan_app railsan_dds railsan_ros2
                      railsan_policy railsan_wire railsan_runner CLI11::CLI11 spdlog::spdlog fmt::fmt railsan_warnings)
