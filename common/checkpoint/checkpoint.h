#pragma once
// Checkpoints of a robot's learner (Protobuf, schema in checkpoint.proto) and of its replay buffer.
//
// A file is a 24-byte header — an 8-byte magic, the schema version, a reserved word and the
// payload length, little-endian — then the serialized message, then the FNV-1a 64 of the payload.
// A file that is missing, truncated, corrupt, of another schema, or made for another
// configuration or network gives a CheckpointError naming the file and the problem; the learner
// is left untouched. Files are written to a temporary name and renamed, so a crash mid-write never
// leaves a half checkpoint under the real name.
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "checkpoint/checkpoint_error.h"
#include "dqn/learner.h"

namespace railsan::checkpoint {

inline constexpr std::uint32_t kSchemaVersion = 1;
// Replay snapshots: 1 (one-step transitions, uniform replay), 2 (n-step horizons, priorities).
// A buffer that needs neither is still written as 1; both are read.
inline constexpr std::uint32_t kReplaySchemaVersion = 3;

// Where the learner comes from: informative, shown by `railsan team` and in logs.
struct Provenance {
  std::uint32_t agent_id = 0;
  std::string station;
  std::uint32_t map_rows = 0, map_cols = 0;
  std::uint64_t map_hash = 0;
  std::uint64_t episodes = 0;  // episodes the learner has played
  std::string created_at;      // set by save (UTC, ISO 8601)
};

// The provenance of robot `agent_id`'s learner on `map` after `episodes` episodes.
Provenance provenance_for(std::uint32_t agent_id, const sim::StationMap& map, std::uint64_t episodes);

enum class Content {
  full,          // networks, optimiser, counters, random state: training resumes exactly
  weights_only,  // the main network and counters (a shipped team): a quarter of the size
};

struct Info {
  Provenance provenance;
  std::string preset;
  std::string architecture;
  bool weights_only = false;
  long env_steps = 0, train_steps = 0;
  std::size_t parameters = 0;
};

// Where agent `id` keeps its files in a team folder: agent-<id>.ckpt and agent-<id>.replay.
std::filesystem::path agent_checkpoint(const std::filesystem::path& team_dir, std::uint32_t id);
std::filesystem::path agent_replay(const std::filesystem::path& team_dir, std::uint32_t id);

void save(const std::filesystem::path& file, dqn::DqnLearner& learner, int footprint_radius_cells,
          const Provenance& provenance, Content content = Content::full);
// Loads into a learner built with the same configuration, encoder and footprint.
Provenance load(const std::filesystem::path& file, dqn::DqnLearner& learner, int footprint_radius_cells);
Info inspect(const std::filesystem::path& file);
// Copies a checkpoint without its target network, optimiser and random state (to ship a team).
void export_weights_only(const std::filesystem::path& from, const std::filesystem::path& to);

// The replay buffer, slot by slot, its observation maps (rows x cols) stored once each, with the
// slots' priorities when it is prioritized. A prioritized buffer loaded from a file without
// priorities gives every slot priority 1; a uniform one ignores stored priorities.
void save_replay(const std::filesystem::path& file, const dqn::ReplayBuffer& replay, int rows, int cols);
void load_replay(const std::filesystem::path& file, dqn::ReplayBuffer& replay, int rows, int cols);

}  // namespace railsan::checkpoint
