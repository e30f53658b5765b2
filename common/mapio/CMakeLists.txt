add_library(railsan_mapio map_loader.cpp map_writer.cpp)
target_include_directories(railsan_mapio PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(railsan_mapio PUBLIC railsan_sim PRIVATE OpenCV::imgcodecs yaml-cpp fmt::fmt railsan_warnings)
