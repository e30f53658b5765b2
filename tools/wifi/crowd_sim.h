#pragma once
// The simulated station crowd behind `railsan-wifi simulate` and `railsan-wifi generate`: people
// arrive through the entrances at a visitors-per-hour profile, visit ticket offices, shops and the
// departures board, and leave through the platform gate of their train; arriving trains empty
// their passengers at a gate, who walk out through an entrance. Trains follow a timetable when one
// is given (each departing passenger takes a train 10 to 40 minutes ahead), else a fixed headway
// at random gates. A WiFi network sees each person every few tens of seconds, a few metres off.
// Deterministic for a seed.
#include <array>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "grid/grid_paths.h"
#include "base/rng.h"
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

// One train in a timetable (which repeats every day).
struct TrainEvent {
  double time_s;    // seconds since midnight, local time, in [0, 86400)
  int gate;         // index into the station's gates, 0-based, in `places:` order (platform 1 is 0)
  bool arrival;     // arrival (people alight) or departure (people board)
  int passengers;   // arrival: how many alight (times CrowdProfile::scale); departure: its weight
};

// A timetable file (CSV): `#` comments and blank lines anywhere, a header naming the columns
// time,platform,event,passengers (any order, any case, extra columns ignored), then one train per
// line: HH:MM or HH:MM:SS, platform 1..`gates`, arrival or departure, a positive number of
// passengers. Returns the trains sorted by time (a stable sort: ties keep the file's order).
// Throws std::runtime_error "<file>:<line>: <problem>" naming the field and its value, or
// "<file>: ..." for a file that cannot be read, has no header or has no train at all.
std::vector<TrainEvent> load_timetable(const std::string& path, int gates);
std::vector<TrainEvent> load_timetable(std::istream& in, const std::string& name_for_errors, int gates);

// The station file's top-level `timetable:` (a path relative to the station file's folder, or
// absolute), resolved; "" when there is none. Throws std::runtime_error naming the file when it
// cannot be read or `timetable` is not a string.
std::string timetable_path_of(const std::string& station_file);

// How far ahead a departing passenger's train leaves, from the time they enter the station.
inline constexpr double kDepartureEarliest_s = 10 * 60.0;
inline constexpr double kDepartureLatest_s = 40 * 60.0;

// The departures a passenger who enters at `now_s` may take: those leaving 10 to 40 minutes later
// (both ends included, the day wrapping at midnight); when there is none, the first one leaving
// at least 10 minutes later, wrapping (all of them if several leave at that same time). Indices
// into `timetable`, in its order; empty only when the timetable has no departure.
std::vector<std::size_t> departure_choices(const std::vector<TrainEvent>& timetable, double now_s);

struct CrowdProfile {
  // People entering per hour, hour 0 to 23 (local time); scaled by `scale`.
  std::array<double, 24> visitors_per_hour{{300, 150, 100, 100, 200, 800, 2500, 5000, 6000, 4000, 3000, 3000,
                                            3500, 3500, 3000, 3000, 4000, 5500, 6000, 4500, 3000, 2000, 1200, 600}};
  double scale = 1.0;
  // Without a timetable: a departure (and an arrival) every 6 minutes, at a random gate, and the
  // arriving passengers per train as a share of one train's departures.
  double train_every_s = 360.0;
  double alighting_share = 0.8;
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

  // Trains from now on follow `timetable` (gates 0-based, as load_timetable gives them) instead of
  // the fixed headway; an empty one restores the headway. Arrivals due before the current time
  // are not replayed. Throws std::invalid_argument for a gate the station does not have.
  void set_timetable(std::vector<TrainEvent> timetable);

  // Advances one second at a time from the current time to `until_s` (seconds since midnight),
  // calling `on_sighting` in time order.
  void run_until(double until_s, const std::function<void(const Sighting&)>& on_sighting);
  void start_at(double time_s) {
    now_s_ = time_s;
    arrivals_cursor_valid_ = false;
  }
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
  int departure_gate();
  void timetable_arrivals();
  void step_person(Person& p);
  std::string new_device();

  std::shared_ptr<const sim::StationMap> map_;
  std::vector<Place> places_;
  std::vector<grid::DistanceField> fields_;  // per place: steps to it
  CrowdProfile profile_;
  base::Rng rng_;
  double now_s_ = 0.0;
  double next_train_s_ = 0.0;
  std::vector<TrainEvent> timetable_;  // sorted by time; empty: the fixed headway
  std::vector<int> gates_;             // place index of each gate, in `places:` order
  std::vector<std::size_t> arrivals_;  // indices into timetable_ of its arrivals, by time
  bool arrivals_cursor_valid_ = false;
  std::size_t next_arrival_ = 0;       // the next arrival due, in arrivals_ ...
  double next_arrival_day_s_ = 0.0;    // ... on the day starting at this time
  double arrivals_due_ = 0.0;  // fractional people owed to the Poisson-like arrival stream
  std::uint64_t devices_ = 0;
  std::vector<Person> people_;
};

}  // namespace railsan::wifi
