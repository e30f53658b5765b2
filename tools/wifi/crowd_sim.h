#pragma once
// The simulated station crowd behind `railsan-wifi simulate` and `railsan-wifi generate`: people
// arrive through the entrances at a visitors-per-hour profile, visit ticket offices, shops and the
// departures board, and leave through the platform gate of their train; arriving trains empty
// their passengers at a gate, who walk out through an entrance. A WiFi network sees each person
// every few tens of seconds, a few metres off. Deterministic for a seed.
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "policy/grid_paths.h"
#include "sim/rng.h"
#include "sim/station_map.h"

namespace railsan::wifi {

// A place people go to, in map cells. Kinds: entrance, gate, ticket, shop, board.
struct Place {
  std::string kind;
  sim::Cell cell;
  double weight = 1.0;  // how often it is chosen among places of its kind
};

// The places of a station file (YAML: a `places` list of {kind, x_m, y_m, weight}), mapped with
// the map's own origin and resolution. Throws std::runtime_error naming the file and entry when a
// place is malformed, off the floor, or when a kind the crowd needs (entrance, gate) is missing.
std::vector<Place> load_places(const std::string& station_file, const sim::StationMap& map);

struct CrowdProfile {
  // People entering per hour, hour 0 to 23 (local time); scaled by `scale`.
  std::array<double, 24> visitors_per_hour{{300, 150, 100, 100, 200, 800, 2500, 5000, 6000, 4000, 3000, 3000,
                                            3500, 3500, 3000, 3000, 4000, 5500, 6000, 4500, 3000, 2000, 1200, 600}};
  double scale = 1.0;
  double train_every_s = 360.0;   // a departure (and an arrival) every 6 minutes, at a random gate
  double alighting_share = 0.8;   // arriving passengers per train, as a share of one train's departures
  double walk_cells_per_s = 1.3;  // 1.3 m/s on a 1 m grid
  double sighting_every_s = 30.0; // how often the WiFi network sees a device
  double error_sd_m = 3.0;        // positioning error (Cisco Meraki, ~3 m)
};

// One WiFi sighting: a device id as the network reports it (a MAC-like string: the raw
// identifier that railsan-wifi hashes on input), where it was seen, and the claimed accuracy.
struct Sighting {
  double time_s;
  std::string device;
  double x_m, y_m;
  double accuracy_m;
};

class CrowdSimulator {
 public:
  CrowdSimulator(std::shared_ptr<const sim::StationMap> map, std::vector<Place> places, CrowdProfile profile,
                 std::uint64_t seed);

  // Advances one second at a time from the current time to `until_s` (seconds since midnight),
  // calling `on_sighting` in time order.
  void run_until(double until_s, const std::function<void(const Sighting&)>& on_sighting);
  void start_at(double time_s) { now_s_ = time_s; }
  double now_s() const { return now_s_; }
  std::size_t people() const { return people_.size(); }

 private:
  struct Person {
    std::string device;
    sim::Cell at;
    std::vector<int> plan;  // places still to visit, last one the exit (a gate or an entrance)
    double dwell_left_s = 0.0;
    double next_sighting_s = 0.0;
    double walk_credit = 0.0;
  };
  void spawn(int place, std::vector<int> plan);
  int pick(const std::string& kind);
  void step_person(Person& p);
  std::string new_device();

  std::shared_ptr<const sim::StationMap> map_;
  std::vector<Place> places_;
  std::vector<policy::DistanceField> fields_;  // per place: steps to it
  CrowdProfile profile_;
  sim::Rng rng_;
  double now_s_ = 0.0;
  double next_train_s_ = 0.0;
  double arrivals_due_ = 0.0;  // fractional people owed to the Poisson-like arrival stream
  std::uint64_t devices_ = 0;
  std::vector<Person> people_;
};

}  // namespace railsan::wifi
