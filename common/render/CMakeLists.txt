add_library(railsan_render heatmap_image.cpp)
target_include_directories(railsan_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(railsan_render PUBLIC railsan_sim PRIVATE OpenCV::imgcodecs railsan_warnings)
