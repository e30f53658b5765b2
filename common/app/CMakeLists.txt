add_library(railsan_app process.cpp)
target_include_directories(railsan_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(railsan_app PUBLIC CLI11::CLI11 PRIVATE spdlog::spdlog fmt::fmt OpenCV::core railsan_warnings)
