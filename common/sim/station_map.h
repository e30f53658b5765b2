#pragma once
// The static station: which cells a robot may stand on. Pure data; loading from files lives in
// common/mapio so that the simulation never touches the file system.
#include <cstddef>
#include <string>

#include <opencv2/core.hpp>

namespace railsan::sim {

struct Cell {
  int row = 0;
  int col = 0;
  friend bool operator==(const Cell&, const Cell&) = default;
};

struct StationMap {
  // 1 = free (traversable, can hold priority), 0 = obstacle or unknown. Row 0 is the top of the
  // map image (the ROS map_server convention: the image's top row is the largest y).
  cv::Mat1b free;
  double resolution_m = 1.0;  // metres per cell
  double origin_x_m = 0.0;    // world pose of the lower-left cell (ROS map_server `origin`)
  double origin_y_m = 0.0;
  double origin_yaw_rad = 0.0;
  std::string name;           // for logs and run folders

  int rows() const { return free.rows; }
  int cols() const { return free.cols; }
  bool in_bounds(Cell c) const { return c.row >= 0 && c.col >= 0 && c.row < rows() && c.col < cols(); }
  bool is_free(Cell c) const { return in_bounds(c) && free(c.row, c.col) != 0; }
  std::size_t free_cells() const { return static_cast<std::size_t>(cv::countNonZero(free)); }
};

// Largest map accepted anywhere (loader, server): 16 Mi cells and 8192 cells a side, so a 10x finer
// Termini (1000 x 1720) fits with room to spare while a typo in a resolution cannot exhaust memory.
inline constexpr int kMaxMapSide = 8192;
inline constexpr std::size_t kMaxMapCells = std::size_t{1} << 24;

// Throws std::invalid_argument with a message naming the problem (empty, too large, no free cell,
// resolution <= 0).
void validate_station_map(const StationMap& map);

}  // namespace railsan::sim
