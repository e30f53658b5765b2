add_library(railsan_protocol codec.cpp)
target_include_directories(railsan_protocol PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(railsan_protocol PUBLIC railsan_sim PRIVATE fmt::fmt railsan_warnings)
