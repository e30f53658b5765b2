// WiFi recordings (railsan-wifi replay): CSV, Meraki-style JSON, JSON Lines, arrays of posts,
// detected from the first line. wifi::read_recording reads the bytes against the shipped Termini
// map and its frame (maps/termini/wifi.yaml, which has a geographic reference, so lat/lng
// positions are placed too); the positions it keeps are then grouped as railsan-wifi's updater
// does (latest_per_person, cluster_positions). read_recording never throws on bad input: every
// record is used or counted, read == used + rejected.
#include <sstream>

#include "fuzz_support.h"
#include "wifi/wifi.h"

using namespace railsan;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const auto map = fuzz::termini();
  static const wifi::StationFrame frame = wifi::load_station_frame(fuzz::source_data("maps/termini/wifi.yaml").string());
  std::istringstream in(std::string(fuzz::as_text(data, size)), std::ios::binary);
  std::vector<wifi::Position> positions;
  std::uint64_t errors = 0;
  wifi::ReadOptions options;
  options.on_reject = [&](const wifi::RecordError& e) {
    ++errors;
    if (e.line == 0 || e.message.empty()) __builtin_trap();  // every rejection says where and why
  };
  const wifi::Accounting a = wifi::read_recording(in, frame, *map, "fuzz-salt", [&](const wifi::Position& p) {
    if (!map->is_free(p.cell) || !std::isfinite(p.x_m) || !std::isfinite(p.y_m) || !(p.accuracy_m >= 0.0)) __builtin_trap();
    // The ranges every used record is in (issue 16): a time a replay can step through, a bounded accuracy.
    if (!(p.time_s >= wifi::kMinTime_s && p.time_s <= wifi::kMaxTime_s) || !(p.accuracy_m <= wifi::kMaxAccuracy_m)) __builtin_trap();
    positions.push_back(p);
  }, options);
  if (a.read != a.used + a.rejected_total() || a.used != positions.size() || errors != a.rejected_total()) __builtin_trap();
  (void)wifi::describe(a);
  if (!positions.empty()) {
    const double now = positions.back().time_s;
    (void)wifi::cluster_positions(wifi::latest_per_person(positions, 10.0, now), 3.0);
  }
  return 0;
}
