# The game as a multi-agent environment: an episode with its robots' encoded observations, and a
# batch of them on threads (the `railsan` Python module binds it: python/).
add_library(railsan_env env_core.cpp vector_core.cpp)
target_include_directories(railsan_env PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
find_package(Threads REQUIRED)
target_link_libraries(railsan_env PUBLIC railsan_sim railsan_dqn PRIVATE railsan_protocol railsan_render fmt::fmt Threads::Threads
                      railsan_warnings)
