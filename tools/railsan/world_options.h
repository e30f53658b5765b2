#pragma once
// The options every command that builds a world shares.
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands.h"
#include "config/config_io.h"
#include "mapio/map_loader.h"
#include "sim/episode.h"
#include "sim/sim_config.h"

#include <fmt/format.h>

namespace railsan::cli {

// --map, --config, --set: the world every command starts from.
struct WorldOptions {
  std::string map_path = default_map_path();
  std::string config_path;
  std::vector<std::string> overrides;

  void add_to(CLI::App& cmd) {
    cmd.add_option("--map", map_path, "station map (ROS map_server YAML)")->capture_default_str();
    cmd.add_option("--config", config_path, "simulation config YAML (defaults: `railsan config`)");
    cmd.add_option("--set", overrides, "override one config value, e.g. --set spreading.period_steps=6 (repeatable)");
  }
  sim::SimConfig config() const {
    sim::SimConfig c = config_path.empty() ? sim::SimConfig{} : config::load_sim_config(config_path);
    for (const auto& o : overrides) config::apply_override(c, o);
    sim::require_valid(c);
    return c;
  }
  std::shared_ptr<const sim::StationMap> map() const {
    return std::make_shared<const sim::StationMap>(mapio::load_station_map(map_path));
  }
};

// --footprints, --speeds: a heterogeneous team, one value per robot (or one for all).
struct BodyOptions {
  std::vector<int> footprints;
  std::vector<int> speeds;

  void add_to(CLI::App& cmd) {
    cmd.add_option("--footprints", footprints,
                   "footprint radius of each robot in cells, e.g. 1,2,1,1 (one value: every robot; default: "
                   "cleaning.footprint_radius_cells)")
        ->delimiter(',')->check(CLI::Range(0, sim::kMaxFootprintRadius));
    cmd.add_option("--speeds", speeds, "cells each robot moves per step, e.g. 1,1,2,2 (one value: every robot; default 1)")
        ->delimiter(',')->check(CLI::Range(1, sim::kMaxSpeedCells));
  }
  bool given() const { return !footprints.empty() || !speeds.empty(); }
  // One body per robot; empty when neither option was given (the paper's robots). Throws when a
  // list has neither one value nor one per robot.
  std::vector<sim::RobotBody> bodies(int robots, const sim::SimConfig& config) const {
    if (!given()) return {};
    auto pick = [&](const std::vector<int>& v, int fallback, const char* name, int k) {
      if (v.empty()) return fallback;
      if (v.size() == 1) return v[0];
      if (v.size() != static_cast<std::size_t>(robots)) {
        throw std::invalid_argument(fmt::format("--{} has {} values for {} robots (give one, or one per robot)", name,
                                                v.size(), robots));
      }
      return v[static_cast<std::size_t>(k)];
    };
    std::vector<sim::RobotBody> out;
    for (int k = 0; k < robots; ++k) {
      out.push_back({pick(footprints, config.cleaning.footprint_radius_cells, "footprints", k), pick(speeds, 1, "speeds", k)});
    }
    return out;
  }
};

}  // namespace railsan::cli
