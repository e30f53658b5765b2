// The map image (PGM or PNG, decoded by OpenCV's imread as mapio::load_station_map does): the
// bytes are the image file that a map YAML names. The YAML is one of three fixed ones (trinary;
// scale with negate; raw), picked by the input's length, so that every mode sees every image.
#include "fuzz_support.h"

using namespace railsan;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool yaml_ready = [] {
    fuzz::write_file("trinary.yaml", "image: map.img\nresolution: 0.5\norigin: [1.0, -2.0, 0.1]\n");
    fuzz::write_file("scale.yaml", "image: map.img\nresolution: 1.0\nnegate: 1\nmode: scale\nfree_thresh: 0.3\n");
    fuzz::write_file("raw.yaml", "image: map.img\nresolution: 2.0\nmode: raw\n");
    return true;
  }();
  (void)yaml_ready;
  static const char* const kYaml[] = {"trinary.yaml", "scale.yaml", "raw.yaml"};
  fuzz::write_file("map.img", fuzz::as_text(data, size));
  try {
    const sim::StationMap map = mapio::load_station_map(fuzz::scratch() / kYaml[size % 3]);
    if (map.free_cells() == 0 || map.rows() > sim::kMaxMapSide || map.cols() > sim::kMaxMapSide) __builtin_trap();
  } catch (const mapio::MapError&) {
  }
  return 0;
}
