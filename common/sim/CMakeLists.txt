add_library(railsan_sim
  station_map.cpp
  sim_config.cpp
  rules.cpp
  crowd.cpp
  episode.cpp)
target_include_directories(railsan_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(railsan_sim PUBLIC railsan_base OpenCV::imgproc fmt::fmt PRIVATE railsan_warnings)
