find_package(Eigen3 3.3 REQUIRED NO_MODULE)
add_library(railsan_nn layers.cpp network.cpp)
target_include_directories(railsan_nn PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(railsan_nn PUBLIC Eigen3::Eigen railsan_sim PRIVATE fmt::fmt railsan_warnings)
