#pragma once
// What railsan-agent --ros2 publishes to ROS 2 (docs/ros2.md): each time the robot acts, its goal
// on /railsan/robot_<id>/goal, the centre of the cell its chosen action leads to (the move rule of
// sim::append_move_path, with the robot's speed). Its own node, railsan_robot_<id>.
#include <cstdint>

#include "ros2/grid.h"
#include "ros2/participant.h"

namespace railsan::ros2 {

class GoalBridge {
 public:
  GoalBridge(int ros_domain, std::uint32_t agent_id);
  void publish(const sim::StationMap& map, sim::Cell from, sim::Action action, int speed_cells);

 private:
  Participant participant_;
  Writer<topics::Goal> goal_writer_;
};

}  // namespace railsan::ros2
