// Station map YAML (ROS map_server format): the bytes are the .yaml file that `--map` names;
// mapio::load_station_map parses it, loads the image it names (a valid PGM is beside it) and
// validates the map. Bad input must give a MapError, nothing else.
#include "fuzz_support.h"

using namespace railsan;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool image_ready = [] {
    // 4 x 3, one obstacle; the seeds name it as "station.pgm".
    fuzz::write_file("station.pgm", std::string("P5\n4 3\n255\n") + std::string("\xff\xff\xff\x00\xff\xff\xff\xff\xff\xfe\xcd\xff", 12));
    return true;
  }();
  (void)image_ready;
  const auto yaml = fuzz::write_file("station.yaml", fuzz::as_text(data, size));
  try {
    const sim::StationMap map = mapio::load_station_map(yaml);
    if (map.free_cells() == 0) __builtin_trap();  // validate_station_map promises a free cell
  } catch (const mapio::MapError&) {
  }
  return 0;
}
