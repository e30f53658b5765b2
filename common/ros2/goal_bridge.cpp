#include "ros2/goal_bridge.h"

#include <spdlog/spdlog.h>

namespace railsan::ros2 {

GoalBridge::GoalBridge(int ros_domain, std::uint32_t agent_id)
    : participant_(ros_domain, "railsan_robot_" + std::to_string(agent_id)),
      goal_writer_(participant_, topics::goal_topic(agent_id)) {
  spdlog::info("ROS 2 bridge: node /railsan_robot_{} on ROS domain {} publishes {}", agent_id, ros_domain,
               topics::goal_topic(agent_id));
}

void GoalBridge::publish(const sim::StationMap& map, sim::Cell from, sim::Action action, int speed_cells) {
  PoseStamped goal = goal_pose(map, goal_cell(map, from, action, speed_cells), time_of(std::chrono::system_clock::now()));
  goal_writer_.write(goal);
}

}  // namespace railsan::ros2
