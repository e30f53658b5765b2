#pragma once
// The world of an environment as Python names it: a map file (or the default station), a config
// file and overrides, a team size, an observation kind and an optional step limit, turned into an
// env::EnvSpec by the same loaders the command line uses (mapio, config), so that their messages
// are the command line's.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "env/env_core.h"

namespace railsan::py {

// The station `railsan run` plays without --map.
std::filesystem::path default_map_path();
// Where the shipped data (maps/, teams/) lives.
std::filesystem::path data_dir();

struct WorldRequest {
  std::optional<std::string> map;     // a ROS map_server YAML file; none: the default station
  std::optional<std::string> config;  // a YAML config file; none: the defaults
  std::vector<std::string> overrides;  // "section.key=value", applied after the file
  int robots = 4;
  std::string observation = "window";
  std::optional<long long> max_steps;  // episode.max_steps, checked as the config checks it
};

// Throws mapio::MapError, sim::ConfigError or std::invalid_argument naming what is wrong.
env::EnvSpec make_spec(const WorldRequest& request);

}  // namespace railsan::py
