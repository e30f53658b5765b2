#include "wifi_options.h"

#include <cstdlib>
#include <filesystem>

#include <CLI/CLI.hpp>

#include "app/argv.h"

namespace railsan::wifi {
namespace {

std::string default_map() {
  const char* env = std::getenv("RAILSAN_DATA_DIR");
  return (std::filesystem::path(env && *env ? env : RAILSAN_SOURCE_DATA_DIR) / "maps" / "termini" / "termini.yaml").string();
}

void add_station(CLI::App* c, WifiOptions& o) {
  c->add_option("--map", o.map_path, "station map (ROS map_server YAML)")->capture_default_str();
  c->add_option("--station", o.station, "station file: the WiFi frame and the places of the crowd (default: wifi.yaml "
                                        "beside the map)");
}

void add_updates(CLI::App* c, WifiOptions& o) {
  UpdateOptions& u = o.updates;
  c->add_option("--salt-file", o.salt_file, "salt of the id hash, first line (default $RAILSAN_WIFI_SALT, else random)");
  c->add_option("--update-s", u.update_s, "station seconds between updates")->check(CLI::Range(0.1, 86400.0))
      ->capture_default_str();
  c->add_option("--window-s", u.window_s, "a sighting counts this long")->check(CLI::Range(1.0, 86400.0))->capture_default_str();
  c->add_option("--link-m", u.link_m, "people closer than this form one cluster")->check(CLI::Range(0.1, 100.0))
      ->capture_default_str();
  c->add_option("--speed", u.speed, "station seconds per wall second (0: as fast as possible)")
      ->check(CLI::Range(0.0, 1e6))->capture_default_str();
  c->add_option("--linger-s", u.linger_s, "stay this long after the last update (late readers still get it)")
      ->check(CLI::Range(0.0, 86400.0))->capture_default_str();
  c->add_option("--domain", u.domain, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
  c->add_option("--security", u.security_dir,
                "run with DDS-Security as identity 'wifi' of this folder (deploy/security/make-pki.sh)");
  c->add_option("--report", o.report, "write the record accounting as JSON here");
}

void add_crowd(CLI::App* c, CrowdOptions& w) {
  c->add_option("--from-h", w.from_h, "start, hours after midnight")->check(CLI::Range(0.0, 24.0))->capture_default_str();
  c->add_option("--to-h", w.to_h, "end, hours after midnight")->check(CLI::Range(0.0, 24.0))->capture_default_str();
  c->add_option("--scale", w.scale, "visitors per hour, as a share of the default profile")->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  c->add_option("--seed", w.seed, "crowd seed")->capture_default_str();
  c->add_option("--timetable", w.timetable,
                "train timetable (CSV: time,platform,event,passengers); default: the station file's `timetable:`; "
                "none: a train every 6 minutes at a random gate");
}

}  // namespace

std::string_view to_string(WifiCommand c) {
  switch (c) {
    case WifiCommand::replay: return "replay";
    case WifiCommand::simulate: return "simulate";
    case WifiCommand::generate: return "generate";
  }
  return "?";
}

WifiOptions::WifiOptions() : map_path(default_map()) {}

void WifiOptions::add_to(CLI::App& app) {
  const auto chosen = [this](WifiCommand c) { return [this, c](std::size_t) { command = c; }; };
  auto* replay = app.add_subcommand("replay", "replay a recording (CSV or Meraki-style JSON), at its own pace or faster");
  replay->preparse_callback(chosen(WifiCommand::replay));
  replay->add_option("recording", recording, "the recording file")->required();
  add_station(replay, *this);
  add_updates(replay, *this);

  auto* simulate = app.add_subcommand("simulate", "publish a simulated crowd (visitors per hour, trains, places)");
  simulate->preparse_callback(chosen(WifiCommand::simulate));
  add_station(simulate, *this);
  add_updates(simulate, *this);
  add_crowd(simulate, crowd);

  auto* generate = app.add_subcommand("generate", "write a synthetic recording (CSV) of the simulated crowd");
  generate->preparse_callback(chosen(WifiCommand::generate));
  generate->add_option("--out", out, "CSV file to write")->required();
  add_station(generate, *this);
  add_crowd(generate, crowd);
}

std::vector<std::string> WifiOptions::to_argv() const {
  const WifiOptions d;
  app::ArgvBuilder a;
  a.positional(std::string(to_string(command)));
  if (command == WifiCommand::replay) a.positional(recording);
  if (command == WifiCommand::generate) a.value("--out", out);
  a.unless_default("--map", map_path, d.map_path).unless_default("--station", station, d.station);
  if (command != WifiCommand::generate) {
    const UpdateOptions& u = updates;
    a.unless_default("--salt-file", salt_file, d.salt_file)
        .unless_default("--update-s", u.update_s, d.updates.update_s)
        .unless_default("--window-s", u.window_s, d.updates.window_s)
        .unless_default("--link-m", u.link_m, d.updates.link_m)
        .unless_default("--speed", u.speed, d.updates.speed)
        .unless_default("--linger-s", u.linger_s, d.updates.linger_s)
        .unless_default("--domain", u.domain, d.updates.domain)
        .unless_default("--security", u.security_dir, d.updates.security_dir)
        .unless_default("--report", report, d.report);
  }
  if (command != WifiCommand::replay) {
    const CrowdOptions& c = crowd;
    a.unless_default("--from-h", c.from_h, d.crowd.from_h)
        .unless_default("--to-h", c.to_h, d.crowd.to_h)
        .unless_default("--scale", c.scale, d.crowd.scale)
        .unless_default("--seed", c.seed, d.crowd.seed)
        .unless_default("--timetable", c.timetable, d.crowd.timetable);
  }
  return a.take();
}

}  // namespace railsan::wifi
