#pragma once
// railsan-wifi's options, declared once: `add_to` puts its subcommands and their options on its
// command line, `to_argv` turns a set of them back into one (how `railsan run --crowd wifi` starts it).
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace CLI {
class App;
}

namespace railsan::wifi {

// replay: a recording; simulate: the simulated crowd; generate: a synthetic recording to a file.
enum class WifiCommand { replay, simulate, generate };
std::string_view to_string(WifiCommand c);

// How sightings become published updates (replay and simulate).
struct UpdateOptions {
  double update_s = 15.0;  // station seconds between updates (the server folds one per update period)
  double window_s = 60.0;  // a person's latest sighting counts this long
  double link_m = 3.0;     // people closer than this (the positioning error) are one cluster
  double speed = 1.0;      // station seconds per wall second; 0: as fast as possible
  double linger_s = 5.0;   // stay this long after the last update, so that late readers still get it
  int domain = 0;
  std::string security_dir;  // DDS-Security: deploy/security/make-pki.sh's folder (identity "wifi")
  bool operator==(const UpdateOptions&) const = default;
};

// The simulated crowd (simulate and generate).
struct CrowdOptions {
  double from_h = 7.0, to_h = 8.0;  // hours after midnight
  double scale = 1.0;               // visitors per hour, as a share of the default profile
  std::uint64_t seed = 1;
  std::string timetable;  // "": the station file's; "none": the fixed headway
  bool operator==(const CrowdOptions&) const = default;
};

struct WifiOptions {
  WifiCommand command = WifiCommand::simulate;
  std::string map_path;  // default: the shipped station's map
  std::string station;   // default: wifi.yaml beside the map
  std::string recording;  // replay
  std::string salt_file, report;  // replay, simulate
  UpdateOptions updates;          // replay, simulate
  CrowdOptions crowd;             // simulate, generate
  std::string out;                // generate

  WifiOptions();
  // The three subcommands and their options (not --log-level); the one parsed sets `command`.
  void add_to(CLI::App& app);
  // The arguments (without the program), subcommand first, that parse back into these options.
  std::vector<std::string> to_argv() const;
  bool operator==(const WifiOptions&) const = default;
};

}  // namespace railsan::wifi
