# railsan-wifi: the WiFi side (recordings, the simulated crowd) publishing over DDS.
add_library(railsan_crowd_sim STATIC crowd_sim.cpp)
target_include_directories(railsan_crowd_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(railsan_crowd_sim PUBLIC railsan_wifi railsan_grid railsan_sim PRIVATE yaml-cpp fmt::fmt railsan_warnings)

# Its options, declared once: railsan-wifi parses them, `railsan run --crowd wifi` writes them (to_argv).
add_library(railsan_wifi_options STATIC wifi_options.cpp)
target_include_directories(railsan_wifi_options PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(railsan_wifi_options PRIVATE RAILSAN_SOURCE_DATA_DIR="${RAILSAN_DATA_DIR}")
target_link_libraries(railsan_wifi_options PRIVATE railsan_app CLI11::CLI11 fmt::fmt railsan_warnings)

add_executable(railsan-wifi main.cpp)
target_compile_definitions(railsan-wifi PRIVATE RAILSAN_SOURCE_DATA_DIR="${RAILSAN_DATA_DIR}")
target_link_libraries(railsan-wifi PRIVATE railsan_wifi_options railsan_crowd_sim railsan_wifi railsan_dds railsan_app railsan_mapio
                      CLI11::CLI11 spdlog::spdlog fmt::fmt nlohmann_json::nlohmann_json railsan_warnings)
