#pragma once
// team.json, the description of a team folder (railsan train / eval / team): preset, robots,
// station, seed, episodes played so far, and the robots' bodies for a heterogeneous team.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "sim/episode.h"

namespace railsan::cli {

struct TeamFile {
  std::string preset;
  int robots = 0;
  std::string station;
  std::uint64_t seed = 1;
  int episodes = 0;
  std::vector<sim::RobotBody> bodies;  // heterogeneous teams; empty: the paper's robots
};

std::filesystem::path team_file(const std::filesystem::path& dir);
// nullopt when the folder has no team.json; std::invalid_argument "<file>: not a valid team file:
// <problem>" when it is not JSON, misses a field, or holds a value of the wrong type or range.
std::optional<TeamFile> read_team(const std::filesystem::path& dir);
// Written to team.json.tmp and renamed.
void write_team(const std::filesystem::path& dir, const TeamFile& t);

}  // namespace railsan::cli
