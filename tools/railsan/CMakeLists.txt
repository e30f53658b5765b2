# team.json (a team folder's description), on its own for tests/fuzz.
add_library(railsan_team_file STATIC team_file.cpp)
target_include_directories(railsan_team_file PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(railsan_team_file PUBLIC railsan_sim PRIVATE nlohmann_json::nlohmann_json fmt::fmt railsan_warnings)

add_executable(railsan main.cpp children.cpp commands.cpp launcher.cpp learn_commands.cpp learning_curve.cpp plot.cpp experiment.cpp experiment_results.cpp map_commands.cpp)
target_compile_definitions(railsan PRIVATE RAILSAN_SOURCE_DATA_DIR="${RAILSAN_DATA_DIR}")
target_link_libraries(railsan PRIVATE railsan_server_options railsan_agent_options railsan_wifi_options railsan_dashboard_options railsan_team_file railsan_checkpoint railsan_app railsan_dds railsan_runner railsan_mapio railsan_mapgen railsan_config railsan_policy railsan_render
                      CLI11::CLI11 spdlog::spdlog fmt::fmt railsan_warnings)
# `railsan run` starts these (the dashboard with --dashboard); build them with it.
add_dependencies(railsan railsan-server railsan-agent railsan-dashboard)
