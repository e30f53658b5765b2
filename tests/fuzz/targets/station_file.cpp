// The WiFi station file (maps/<station>/wifi.yaml, railsan-wifi --station): the bytes are the
// file, read by its three readers as railsan-wifi does: wifi::load_station_frame (the `wifi:`
// frame), wifi::timetable_path_of (`timetable:`) and wifi::load_places (`places:`, on the Termini
// map). Each reports bad input as a std::runtime_error naming the file.
#include "crowd_sim.h"
#include "fuzz_support.h"
#include "wifi/wifi.h"

using namespace railsan;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const auto map = fuzz::termini();
  const std::string file = fuzz::write_file("wifi.yaml", fuzz::as_text(data, size)).string();
  try {
    const wifi::StationFrame f = wifi::load_station_frame(file);
    if (!std::isfinite(f.origin_x_m) || !std::isfinite(f.origin_y_m) || !std::isfinite(f.rotation_rad)) __builtin_trap();
  } catch (const std::runtime_error&) {
  }
  try {
    (void)wifi::timetable_path_of(file);
  } catch (const std::runtime_error&) {
  }
  try {
    for (const wifi::Place& p : wifi::load_places(file, *map))
      if (!map->is_free(p.cell) || !(p.weight > 0.0)) __builtin_trap();
  } catch (const std::runtime_error&) {
  }
  return 0;
}
