# Station-like maps from a seed (railsan map generate): depends on sim and base only.
add_library(railsan_mapgen station_generator.cpp)
target_include_directories(railsan_mapgen PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(railsan_mapgen PUBLIC railsan_sim PRIVATE OpenCV::imgproc fmt::fmt railsan_warnings)
