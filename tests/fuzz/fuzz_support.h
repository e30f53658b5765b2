#pragma once
// What the fuzz targets share: a private scratch folder for the parsers that read files, the
// shipped station map, and a small drawn one. No target catches more than the errors the code
// under test documents: anything else (another exception, a crash, a sanitizer report) is a bug.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "mapio/map_loader.h"
#include "sim/station_map.h"

namespace railsan::fuzz {
namespace fs = std::filesystem;

// A folder of this process's own (removed at exit), for the files a target hands to a loader.
inline const fs::path& scratch() {
  static const fs::path dir = [] {
    fs::path d = fs::temp_directory_path() / ("railsan-fuzz-" + std::to_string(::getpid()));
    fs::create_directories(d);
    std::atexit([] {
      std::error_code ec;
      fs::remove_all(scratch(), ec);
    });
    return d;
  }();
  return dir;
}

inline fs::path write_file(const std::string& name, std::string_view bytes) {
  const fs::path p = scratch() / name;
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return p;
}

inline std::string_view as_text(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

inline fs::path source_data(const std::string& relative) { return fs::path(RAILSAN_SOURCE_DATA_DIR) / relative; }

// The shipped Roma Termini map, as the server and railsan-wifi load it.
inline std::shared_ptr<const sim::StationMap> termini() {
  static const auto map =
      std::make_shared<const sim::StationMap>(mapio::load_station_map(source_data("maps/termini/termini.yaml")));
  return map;
}

// A small map: '.' free, '#' obstacle; 1 m cells, origin (0, 0).
inline std::shared_ptr<const sim::StationMap> drawn_map(const std::vector<std::string>& rows) {
  auto map = std::make_shared<sim::StationMap>();
  map->free = cv::Mat1b(static_cast<int>(rows.size()), static_cast<int>(rows[0].size()), static_cast<unsigned char>(0));
  for (int r = 0; r < map->free.rows; ++r)
    for (int c = 0; c < map->free.cols; ++c)
      map->free(r, c) = rows[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)] == '.' ? 1 : 0;
  map->name = "drawn";
  return map;
}

// The map the checkpoint and server-state targets use (make_seeds.cpp writes their seeds for it).
inline std::shared_ptr<const sim::StationMap> small_station() {
  static const auto map = drawn_map({
      "........",
      "..##....",
      "........",
      ".....#..",
      "........",
      "........",
  });
  return map;
}

}  // namespace railsan::fuzz
