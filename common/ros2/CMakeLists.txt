# The ROS 2 bridge (docs/ros2.md): the ROS messages of railsan's grid (grid.h, pure), over the ROS
# types of idl/ros2 (railsan_ros2_idl); railsan's own wire is not involved.
add_library(railsan_ros2_grid grid.cpp)
target_include_directories(railsan_ros2_grid PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(railsan_ros2_grid PUBLIC railsan_ros2_idl railsan_sim PRIVATE railsan_warnings)
