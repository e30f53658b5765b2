#pragma once
// railsan's grid as ROS 2 sees it (docs/ros2.md), as pure functions over the generated ROS types:
// no participant, no I/O. Conventions:
// - The map frame is map_server's: cell (0, 0) of an OccupancyGrid is the map's bottom-left cell,
//   at `origin`, and its data are row-major from there, so data row 0 is the image's (railsan's)
//   last row. Nav2's map_server flips the PGM the same way.
// - A robot or a goal stands at its cell's centre: railsan's (row, col) is at
//   origin + R(yaw) * ((col + 0.5) * resolution, (rows - 1 - row + 0.5) * resolution).
#include <chrono>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "geometry_msgsPubSubTypes.h"
#include "nav_msgsPubSubTypes.h"
#include "sim/actions.h"
#include "sim/station_map.h"

namespace railsan::ros2 {

using Time = builtin_interfaces::msg::dds_::Time_;
using Point = geometry_msgs::msg::dds_::Point_;
using Pose = geometry_msgs::msg::dds_::Pose_;
using PoseArray = geometry_msgs::msg::dds_::PoseArray_;
using PoseStamped = geometry_msgs::msg::dds_::PoseStamped_;
using OccupancyGrid = nav_msgs::msg::dds_::OccupancyGrid_;

// Every message railsan publishes is in this frame (header.frame_id).
inline constexpr const char* kMapFrame = "map";

// builtin_interfaces/Time of a wall-clock instant (seconds since the epoch, nanoseconds in [0, 1e9)).
Time time_of(std::chrono::system_clock::time_point t);

// The pose of the cell centre of `cell` in the map frame, facing along the map's x axis.
Pose cell_centre(const sim::StationMap& map, sim::Cell cell);

// `image_order` (rows x cols, row 0 = the image's top row) as OccupancyGrid data: row-major from
// the bottom row up.
std::vector<std::int8_t> bottom_up(const cv::Mat_<signed char>& image_order);

// The heatmap's cells in image order: a free cell round(100 * priority), priority = q / 65535 (the
// frame's 16-bit quantization), every other cell 100 (occupied: no robot goes there, whatever the
// map calls it). `priority_q` has rows x cols values, row-major (protocol::HeatmapFrame).
cv::Mat_<signed char> heatmap_cells(const sim::StationMap& map, std::span<const std::uint16_t> priority_q);

// An OccupancyGrid of `cells` (image order, the map's size) with the map's resolution and origin
// (info.origin: the bottom-left cell's corner and the map's yaw), info.map_load_time `loaded`.
OccupancyGrid occupancy_grid(const sim::StationMap& map, const cv::Mat_<signed char>& cells, Time stamp, Time loaded);

// One pose per robot, in the order given (agent-id order), at their cell centres.
PoseArray robot_poses(const sim::StationMap& map, std::span<const sim::Cell> robots, Time stamp);

// The cell a robot at `from` reaches with `action` in one step of `speed_cells` moves (the move
// rule: sim::append_move_path).
sim::Cell goal_cell(const sim::StationMap& map, sim::Cell from, sim::Action action, int speed_cells);

// A goal at the centre of `cell`.
PoseStamped goal_pose(const sim::StationMap& map, sim::Cell cell, Time stamp);

}  // namespace railsan::ros2
