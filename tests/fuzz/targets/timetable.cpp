// The crowd's train timetable CSV (railsan-wifi --timetable, or the station file's `timetable:`):
// wifi::load_timetable on the bytes, for a station of 21 gates (Termini's). Bad input is a
// std::runtime_error "<file>:<line>: <problem>".
#include <sstream>

#include "crowd_sim.h"
#include "fuzz_support.h"

using namespace railsan;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(fuzz::as_text(data, size)));
  try {
    const auto trains = wifi::load_timetable(in, "timetable.csv", 21);
    for (const auto& t : trains)
      if (t.gate < 0 || t.gate >= 21 || t.passengers < 1 || !(t.time_s >= 0.0 && t.time_s < 86400.0)) __builtin_trap();
    (void)wifi::departure_choices(trains, 3600.0);
  } catch (const std::runtime_error&) {
  }
  return 0;
}
