#pragma once
// Small hand-drawn stations for the simulation tests: '.' free, '#' obstacle.
#include <memory>
#include <string>
#include <vector>

#include "sim/station_map.h"

namespace railsan::test {

inline std::shared_ptr<const sim::StationMap> drawn_map(const std::vector<std::string>& rows) {
  auto map = std::make_shared<sim::StationMap>();
  map->free = cv::Mat1b(static_cast<int>(rows.size()), static_cast<int>(rows[0].size()), static_cast<unsigned char>(0));
  for (int r = 0; r < map->free.rows; ++r)
    for (int c = 0; c < map->free.cols; ++c) map->free(r, c) = rows[r][c] == '.' ? 1 : 0;
  map->name = "drawn";
  return map;
}

inline std::shared_ptr<const sim::StationMap> open_map(int rows, int cols) {
  return drawn_map(std::vector<std::string>(static_cast<std::size_t>(rows), std::string(static_cast<std::size_t>(cols), '.')));
}

}  // namespace railsan::test
