#include "ros2/server_bridge.h"

#include <spdlog/spdlog.h>

#include "mapio/map_loader.h"

namespace railsan::ros2 {

ServerBridge::ServerBridge(int ros_domain, const std::string& map_path)
    : map_path_(map_path),
      cells_(mapio::load_map_server_occupancy(map_path)),
      participant_(ros_domain),
      map_writer_(participant_, topics::Map::kRosName),
      heatmap_writer_(participant_, topics::Heatmap::kRosName),
      robots_writer_(participant_, topics::Robots::kRosName) {
  spdlog::info("ROS 2 bridge: node /railsan on ROS domain {} publishes {}, {} and {}", ros_domain,
               topics::Map::kRosName, topics::Heatmap::kRosName, topics::Robots::kRosName);
}

ServerBridge::~ServerBridge() {
  heatmap_writer_.flush(1000);
  robots_writer_.flush(1000);
}

void ServerBridge::publish_map(const sim::StationMap& map) {
  if (cells_.rows != map.rows() || cells_.cols != map.cols()) {
    spdlog::error("ROS 2 bridge: {} has {} x {} cells, the server's map {} x {}; nothing is published to ROS 2",
                  map_path_, cells_.rows, cells_.cols, map.rows(), map.cols());
    return;
  }
  map_ = map;
  map_loaded_ = time_of(std::chrono::system_clock::now());
  OccupancyGrid grid = occupancy_grid(*map_, cells_, map_loaded_, map_loaded_);
  map_writer_.write(grid);
}

void ServerBridge::publish_step(std::span<const std::uint16_t> priority_q, std::span<const sim::Cell> robots) {
  if (!map_) return;
  const Time now = time_of(std::chrono::system_clock::now());
  OccupancyGrid heatmap = occupancy_grid(*map_, heatmap_cells(*map_, priority_q), now, map_loaded_);
  heatmap_writer_.write(heatmap);
  PoseArray poses = robot_poses(*map_, robots, now);
  robots_writer_.write(poses);
}

}  // namespace railsan::ros2
