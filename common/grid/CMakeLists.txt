# Shortest paths and wandering on the station grid: the path-following policies and the simulated
# WiFi crowd move by the same rules.
add_library(railsan_grid grid_paths.cpp)
target_include_directories(railsan_grid PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(railsan_grid PUBLIC railsan_sim PRIVATE railsan_warnings)
