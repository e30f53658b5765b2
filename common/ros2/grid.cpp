#include "ros2/grid.h"

#include <cmath>
#include <stdexcept>

#include "sim/rules.h"

namespace railsan::ros2 {
namespace {

std_msgs::msg::dds_::Header_ header(Time stamp) {
  std_msgs::msg::dds_::Header_ h;
  h.stamp(stamp);
  h.frame_id(kMapFrame);
  return h;
}

// A rotation about z by `yaw` (ROS: x, y, z, w).
geometry_msgs::msg::dds_::Quaternion_ yaw_quaternion(double yaw) {
  geometry_msgs::msg::dds_::Quaternion_ q;
  q.x(0.0);
  q.y(0.0);
  q.z(std::sin(yaw / 2.0));
  q.w(std::cos(yaw / 2.0));
  return q;
}

Pose pose_at(double x, double y, double yaw) {
  Pose p;
  p.position().x(x);
  p.position().y(y);
  p.position().z(0.0);
  p.orientation(yaw_quaternion(yaw));
  return p;
}

}  // namespace

Time time_of(std::chrono::system_clock::time_point t) {
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
  Time time;
  time.sec(static_cast<std::int32_t>(ns / 1'000'000'000));
  time.nanosec(static_cast<std::uint32_t>(ns % 1'000'000'000));
  return time;
}

Pose cell_centre(const sim::StationMap& map, sim::Cell cell) {
  // Offsets from the origin along the map's own axes, then rotated into the map frame by its yaw.
  const double along_x = (cell.col + 0.5) * map.resolution_m;
  const double along_y = (map.rows() - 1 - cell.row + 0.5) * map.resolution_m;
  const double c = std::cos(map.origin_yaw_rad), s = std::sin(map.origin_yaw_rad);
  return pose_at(map.origin_x_m + c * along_x - s * along_y, map.origin_y_m + s * along_x + c * along_y, 0.0);
}

std::vector<std::int8_t> bottom_up(const cv::Mat_<signed char>& image_order) {
  std::vector<std::int8_t> data;
  data.reserve(image_order.total());
  for (int r = image_order.rows - 1; r >= 0; --r) {
    const signed char* row = image_order[r];
    data.insert(data.end(), row, row + image_order.cols);
  }
  return data;
}

cv::Mat_<signed char> heatmap_cells(const sim::StationMap& map, std::span<const std::uint16_t> priority_q) {
  if (priority_q.size() != static_cast<std::size_t>(map.rows()) * static_cast<std::size_t>(map.cols())) {
    throw std::invalid_argument("heatmap_cells: the heatmap's size is not the map's");
  }
  cv::Mat_<signed char> cells(map.rows(), map.cols(), static_cast<signed char>(100));
  std::size_t i = 0;
  for (int r = 0; r < map.rows(); ++r) {
    for (int c = 0; c < map.cols(); ++c, ++i) {
      // round(100 q / 65535), halves up, in integers: floor((200 q + 65535) / 131070).
      const std::uint32_t q = priority_q[i];
      if (map.free(r, c)) cells(r, c) = static_cast<signed char>((200u * q + 65535u) / 131070u);
    }
  }
  return cells;
}

OccupancyGrid occupancy_grid(const sim::StationMap& map, const cv::Mat_<signed char>& cells, Time stamp, Time loaded) {
  if (cells.rows != map.rows() || cells.cols != map.cols()) {
    throw std::invalid_argument("occupancy_grid: the cells are not the map's size");
  }
  OccupancyGrid grid;
  grid.header(header(stamp));
  grid.info().map_load_time(loaded);
  grid.info().resolution(static_cast<float>(map.resolution_m));
  grid.info().width(static_cast<std::uint32_t>(map.cols()));
  grid.info().height(static_cast<std::uint32_t>(map.rows()));
  grid.info().origin(pose_at(map.origin_x_m, map.origin_y_m, map.origin_yaw_rad));
  grid.data(bottom_up(cells));
  return grid;
}

PoseArray robot_poses(const sim::StationMap& map, std::span<const sim::Cell> robots, Time stamp) {
  PoseArray poses;
  poses.header(header(stamp));
  poses.poses().reserve(robots.size());
  for (const sim::Cell& cell : robots) poses.poses().push_back(cell_centre(map, cell));
  return poses;
}

sim::Cell goal_cell(const sim::StationMap& map, sim::Cell from, sim::Action action, int speed_cells) {
  std::vector<sim::Cell> path;
  sim::append_move_path(map, from, action, speed_cells, path);
  return path.empty() ? from : path.back();
}

PoseStamped goal_pose(const sim::StationMap& map, sim::Cell cell, Time stamp) {
  PoseStamped goal;
  goal.header(header(stamp));
  goal.pose(cell_centre(map, cell));
  return goal;
}

}  // namespace railsan::ros2
