# railsan_lockstep: the registry and the lockstep coordinator (lockstep.h), small enough for the
# wire fuzz targets. railsan_server_core: the server without DDS (server_core.h), linked by
# railsan-server and by its unit tests; railsan-server adds the DDS endpoints (server_app.cpp,
# agent_readers.cpp).
add_library(railsan_lockstep lockstep.cpp)
target_include_directories(railsan_lockstep PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(railsan_lockstep PUBLIC railsan_sim railsan_protocol PRIVATE railsan_warnings)

add_library(railsan_server_core server_core.cpp admission.cpp episode_loop.cpp summary.cpp)
target_include_directories(railsan_server_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(railsan_server_core PUBLIC railsan_lockstep railsan_server_options railsan_recorder railsan_runlog railsan_server_state
                      railsan_app nlohmann_json::nlohmann_json
                      PRIVATE railsan_config railsan_mapio spdlog::spdlog fmt::fmt railsan_warnings)

# Its options, declared once: railsan-server parses them, `railsan run` writes them (to_argv).
add_library(railsan_server_options server_options.cpp)
target_include_directories(railsan_server_options PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(railsan_server_options PRIVATE railsan_app CLI11::CLI11 fmt::fmt railsan_warnings)

add_executable(railsan-server main.cpp server_app.cpp agent_readers.cpp)
target_link_libraries(railsan-server PRIVATE railsan_server_core railsan_server_options railsan_dds railsan_ros2 railsan_app CLI11::CLI11 spdlog::spdlog fmt::fmt
                      nlohmann_json::nlohmann_json railsan_warnings)
