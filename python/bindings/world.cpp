#include "world.h"

#include <fmt/format.h>

#include "config/config_io.h"
#include "mapio/map_loader.h"

namespace railsan::py {

std::filesystem::path data_dir() { return RAILSAN_SOURCE_DATA_DIR; }

std::filesystem::path default_map_path() { return data_dir() / "maps" / "termini" / "termini.yaml"; }

env::EnvSpec make_spec(const WorldRequest& request) {
  env::EnvSpec spec;
  const std::filesystem::path map = request.map ? std::filesystem::path(*request.map) : default_map_path();
  spec.map = std::make_shared<const sim::StationMap>(mapio::load_station_map(map));
  spec.config = request.config ? config::load_sim_config(*request.config) : sim::SimConfig{};
  for (const std::string& o : request.overrides) config::apply_override(spec.config, o);
  if (request.max_steps) config::apply_override(spec.config, fmt::format("episode.max_steps={}", *request.max_steps));
  spec.robots = request.robots;
  spec.observation = env::observation_kind(request.observation);
  env::validate(spec);
  return spec;
}

}  // namespace railsan::py
