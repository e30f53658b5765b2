#pragma once
// The server's state (railsan-server --resume): where the run is, the episode being played and the
// run folder's CSV sizes, persisted every few steps so that a killed server continues from the
// last one. Framed like a checkpoint (checkpoint.h); a file that is missing, truncated, corrupt, of
// another schema or made for another map size gives a CheckpointError naming the file and the
// problem.
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "checkpoint/checkpoint_error.h"
#include "sim/episode.h"
#include "sim/sim_config.h"
#include "sim/station_map.h"

namespace railsan::checkpoint {

inline constexpr std::uint32_t kServerStateSchemaVersion = 1;

// What must match for a resume to continue the same run.
struct Fingerprint {
  std::uint64_t map_hash = 0;  // protocol::map_hash
  std::uint64_t run_seed = 0;
  std::uint64_t config_digest = 0;  // config_digest() of the run's SimConfig
  int episodes = 0;
  int first_episode = 0;
  std::string crowd_mode;  // "sim" or "wifi"
  int team_size = 0;
  friend bool operator==(const Fingerprint&, const Fingerprint&) = default;
};

// FNV-1a 64 over every field of the config schema (sim::config_fields): its key and exact value,
// so that any change of a value, and no change of a comment, gives another digest.
std::uint64_t config_digest(const sim::SimConfig& config);

// The first field that differs, as a message naming it ("the run seed is 7 in the saved state, 8
// now"), or nothing when the saved state belongs to this run.
std::optional<std::string> fingerprint_mismatch(const Fingerprint& saved, const Fingerprint& now);

struct ServerState {
  Fingerprint fingerprint;
  int next_episode = 0;  // the episode being played, or the next to start
  bool in_episode = false;
  std::vector<std::uint32_t> team;  // agent ids, in robot index order
  sim::EpisodeSnapshot episode;     // saved and loaded only when in_episode
  double total_reward = 0.0;        // the recorder's running total for the episode
  // In an episode: each robot's rewards so far, by robot index (as many as `team`). A state saved
  // before they were kept holds none: the robots' returns then count from the restart.
  std::vector<double> robot_returns;
  int episodes_done = 0;
  // Byte sizes of the run folder's CSV files when the state was taken.
  std::uint64_t episodes_csv_bytes = 0;
  std::uint64_t steps_csv_bytes = 0;
  std::uint64_t timeline_csv_bytes = 0;
  bool finished = false;  // the run ended normally
  // Free-form counters (rejections, agents_lost, ...), so that the run's summary survives a restart.
  std::map<std::string, std::uint64_t> counters;
};

// Written to `file`.tmp and renamed over `file`: a crash mid-write leaves the previous state whole.
// Throws CheckpointError when the episode's heatmap and wake differ in size or the file cannot be
// written.
void save_server_state(const std::filesystem::path& file, const ServerState& state);
// Checks the frame and that the episode's grids have the size of `map`; Episode::restore checks
// the episode against the map and the config.
ServerState load_server_state(const std::filesystem::path& file, const sim::StationMap& map);

}  // namespace railsan::checkpoint
