#pragma once
// The options every command that builds a world shares.
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands.h"
#include "config/config_io.h"
#include "mapio/map_loader.h"
#include "sim/sim_config.h"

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

}  // namespace railsan::cli
