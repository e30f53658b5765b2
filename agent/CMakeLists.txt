add_executable(railsan-agent main.cpp agent_app.cpp)
target_link_libraries(railsan-agent PRIVATE railsan_checkpoint railsan_dqn railsan_app railsan_dds railsan_policy railsan_protocol railsan_runner CLI11::CLI11
                      spdlog::spdlog fmt::fmt railsan_warnings)
