#include "sim/station_map.h"

#include <stdexcept>

#include <fmt/format.h>

namespace railsan::sim {

void validate_station_map(const StationMap& map) {
  if (map.free.empty()) throw std::invalid_argument("the map has no cells");
  if (map.rows() > kMaxMapSide || map.cols() > kMaxMapSide ||
      static_cast<std::size_t>(map.rows()) * static_cast<std::size_t>(map.cols()) > kMaxMapCells) {
    throw std::invalid_argument(fmt::format("the map is {} x {} cells, larger than the limit of {} cells a side "
                                            "and {} cells in all",
                                            map.rows(), map.cols(), kMaxMapSide, kMaxMapCells));
  }
  if (!(map.resolution_m > 0.0)) {
    throw std::invalid_argument(fmt::format("resolution {} m/cell must be > 0", map.resolution_m));
  }
  if (map.free_cells() == 0) throw std::invalid_argument("the map has no free cell");
}

}  // namespace railsan::sim
