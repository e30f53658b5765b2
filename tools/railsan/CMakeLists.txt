# team.json (a team folder's description), on its own for tests/fuzz.
add_library(railsan_team_file STATIC team_file.cpp)
target_include_directories(railsan_team_file PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(railsan_team_file PUBLIC railsan_sim PRIVATE nlohmann_json::nlohmann_json fmt::fmt railsan_warnings)

# The figures: the learning curve, the OpenCV charts (the plot-free path) and the runner of
# tools/plot/railsan_plot.py (matplotlib), on their own for tests/figures_test.
add_library(railsan_figures STATIC learning_curve.cpp plot.cpp plot_script.cpp)
target_include_directories(railsan_figures PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(railsan_figures PRIVATE RAILSAN_SOURCE_DATA_DIR="${RAILSAN_DATA_DIR}")
target_link_libraries(railsan_figures PUBLIC OpenCV::core PRIVATE railsan_render railsan_runlog OpenCV::imgproc spdlog::spdlog
                      fmt::fmt railsan_warnings)
# The script beside the binaries (build/bin/../share/railsan), where plot_script.cpp looks first.
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/../plot/railsan_plot.py ${CMAKE_BINARY_DIR}/share/railsan/railsan_plot.py COPYONLY)

add_executable(railsan main.cpp children.cpp commands.cpp launcher.cpp learn_commands.cpp experiment.cpp experiment_results.cpp map_commands.cpp)
target_compile_definitions(railsan PRIVATE RAILSAN_SOURCE_DATA_DIR="${RAILSAN_DATA_DIR}")
target_link_libraries(railsan PRIVATE railsan_figures railsan_server_options railsan_agent_options railsan_wifi_options railsan_dashboard_options railsan_team_file railsan_checkpoint railsan_app railsan_dds railsan_runner railsan_mapio railsan_mapgen railsan_config railsan_policy railsan_render
                      CLI11::CLI11 spdlog::spdlog fmt::fmt railsan_warnings)
# `railsan run` starts these (the dashboard with --dashboard); build them with it.
add_dependencies(railsan railsan-server railsan-agent railsan-dashboard)
