add_library(railsan_server_core lockstep.cpp)
target_include_directories(railsan_server_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(railsan_server_core PUBLIC railsan_sim railsan_protocol PRIVATE railsan_warnings)

# Its options, declared once: railsan-server parses them, `railsan run` writes them (to_argv).
add_library(railsan_server_options server_options.cpp)
target_include_directories(railsan_server_options PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(railsan_server_options PRIVATE railsan_app CLI11::CLI11 fmt::fmt railsan_warnings)

add_executable(railsan-server main.cpp server_app.cpp agent_readers.cpp)
target_link_libraries(railsan-server PRIVATE railsan_server_options railsan_server_state railsan_wifi railsan_app railsan_server_core railsan_dds railsan_recorder railsan_mapio railsan_config
                      railsan_protocol CLI11::CLI11 spdlog::spdlog fmt::fmt nlohmann_json::nlohmann_json railsan_warnings)
