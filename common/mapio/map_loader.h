#pragma once
// Station maps in the ROS map_server format, so maps made with ROS SLAM tools load unchanged:
//   image: termini.pgm          # PGM or PNG, relative to the YAML file
//   resolution: 1.0             # metres per cell, > 0
//   origin: [0.0, 0.0, 0.0]     # pose of the lower-left pixel: x, y (m), yaw (rad)
//   negate: 0                   # 1: white is occupied
//   occupied_thresh: 0.65       # occupancy probability above which a cell is an obstacle
//   free_thresh: 0.196          # occupancy probability below which a cell is free
//   mode: trinary               # trinary | scale | raw
// Cells that are neither free nor occupied (unknown) are treated as obstacles: no robot goes there
// and they hold no priority.
#include <filesystem>
#include <stdexcept>
#include <string>

#include "sim/station_map.h"

namespace railsan::mapio {

// Every load failure; what() is one line: "<file>: <problem>".
class MapError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct MapMetadata {
  std::filesystem::path image;  // as resolved against the YAML file's folder
  double resolution_m = 0.0;
  double origin_x_m = 0.0;
  double origin_y_m = 0.0;
  double origin_yaw_rad = 0.0;
  bool negate = false;
  double occupied_thresh = 0.65;
  double free_thresh = 0.196;
  std::string mode = "trinary";
};

// Parses and checks the YAML side only (throws MapError).
MapMetadata load_map_metadata(const std::filesystem::path& yaml_path);

// Converts a single-channel image (8-bit values, or the float mean of colour channels) to the free
// mask with the ROS semantics above.
cv::Mat1b classify_pixels(const cv::Mat& image, const MapMetadata& meta);

// Loads the YAML and its image and validates the result (limits, at least one free cell).
sim::StationMap load_station_map(const std::filesystem::path& yaml_path);

// The cells as Nav2's map_server loads the image into a nav_msgs/OccupancyGrid (ROS 2 Humble's
// map_io): occupancy p from the pixel as above; p > occupied_thresh: 100, p < free_thresh: 0,
// between: -1 (trinary) or rint(100 (p - free_thresh) / (occupied_thresh - free_thresh)) (scale);
// raw: the pixel value itself, -1 outside [0, 100]. Fully transparent pixels are -1. In image order
// (row 0 = the image's top row); map_server's OccupancyGrid starts at the bottom row instead
// (ros2/grid.h flips it).
inline constexpr signed char kOccupancyFree = 0;
inline constexpr signed char kOccupancyOccupied = 100;
inline constexpr signed char kOccupancyUnknown = -1;
cv::Mat_<signed char> map_server_occupancy(const cv::Mat& image, const MapMetadata& meta);
cv::Mat_<signed char> load_map_server_occupancy(const std::filesystem::path& yaml_path);

// Writes `map` as `yaml_path` and its image beside it (the same name with .pgm): a binary PGM (P5,
// maxval 255, `comment` as its one comment line) with free cells 254 and obstacles 0, and the
// YAML above with the map's resolution and origin, negate 0, the default thresholds and trinary
// mode, so load_station_map gives back the same mask. Throws MapError when either file exists
// and `overwrite` is false, when `yaml_path` does not end in .yaml, or when writing fails.
void write_station_map(const sim::StationMap& map, const std::filesystem::path& yaml_path, bool overwrite,
                       const std::string& comment);

}  // namespace railsan::mapio
