#pragma once
// What railsan-server --ros2 publishes to ROS 2 (docs/ros2.md): the station on /railsan/map once
// (transient local, as map_server's /map), and each step the heatmap on /railsan/heatmap and the
// robots on /railsan/robots. It only observes: nothing it does reaches the run.
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "ros2/grid.h"
#include "ros2/participant.h"

namespace railsan::ros2 {

class ServerBridge {
 public:
  // `map_path`: the station's map_server YAML, read again for the cells as map_server gives them
  // (throws mapio::MapError).
  ServerBridge(int ros_domain, const std::string& map_path);
  // The last step's samples reach the readers that are still repairing them (1 s at most).
  ~ServerBridge();
  ServerBridge(const ServerBridge&) = delete;
  ServerBridge& operator=(const ServerBridge&) = delete;

  // The station, with the cells read from its file (a map of another size is logged and not
  // published: the bridge never stops a run).
  void publish_map(const sim::StationMap& map);
  // One step: `priority_q` row-major over the map's cells (protocol::HeatmapFrame), `robots` by
  // agent id. Ignored before the map.
  void publish_step(std::span<const std::uint16_t> priority_q, std::span<const sim::Cell> robots);

 private:
  std::string map_path_;
  cv::Mat_<signed char> cells_;  // as map_server loads them, image order
  std::optional<sim::StationMap> map_;
  Time map_loaded_{};
  Participant participant_;
  Writer<topics::Map> map_writer_;
  Writer<topics::Heatmap> heatmap_writer_;
  Writer<topics::Robots> robots_writer_;
};

}  // namespace railsan::ros2
