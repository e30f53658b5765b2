add_library(railsan_config config_io.cpp)
target_include_directories(railsan_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(railsan_config PUBLIC railsan_sim PRIVATE yaml-cpp fmt::fmt railsan_warnings)
