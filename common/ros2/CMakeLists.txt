# The ROS 2 bridge (docs/ros2.md): the ROS messages of railsan's grid (grid.h, pure), a participant
# that follows ROS 2's conventions (participant.h), what the server publishes (server_bridge.h) and
# what an agent publishes (goal_bridge.h). Over the ROS types of idl/ros2
# (railsan_ros2_idl); railsan's own wire is not involved.
find_package(fastrtps REQUIRED)

add_library(railsan_ros2_grid grid.cpp)
target_include_directories(railsan_ros2_grid PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(railsan_ros2_grid PUBLIC railsan_ros2_idl railsan_sim PRIVATE railsan_warnings)

add_library(railsan_ros2 participant.cpp server_bridge.cpp goal_bridge.cpp)
target_link_libraries(railsan_ros2 PUBLIC railsan_ros2_grid fastrtps PRIVATE railsan_mapio spdlog::spdlog fmt::fmt railsan_warnings)
