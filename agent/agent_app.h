#pragma once
#include <atomic>
#include <cstdint>
#include <string>

namespace railsan::agent {

struct AgentOptions {
  int domain = 0;
  std::uint32_t id = 0;
  std::string policy = "greedy";
  std::string dqn_preset = "fast";
  // dqn: a team folder to start from (agent-<id>.ckpt and, if present, agent-<id>.replay) ...
  std::string load_dir;
  // ... and one to write checkpoints to, every `checkpoint_every` episodes and at the end.
  std::string save_dir;
  int checkpoint_every = 10;  // 0: only at the end
  bool save_replay = false;   // also write the replay buffer at the end (exact resume)
  bool eval = false;          // greedy and no learning; needs a checkpoint in load_dir
  std::string heartbeat;      // a file rewritten every second while the agent runs (health checks)
  // This robot's body, announced in its hello: the footprint radius (-1: the server's config) and
  // the cells it moves per step.
  int footprint_radius_cells = -1;
  int speed_cells = 1;
  // DDS-Security (docs/security.md): the folder of deploy/security/make-pki.sh, and the identity
  // in it to run as (empty: agent-<id>). Empty folder: no security.
  std::string security_dir;
  std::string identity;
};

// Plays the episodes the server includes this agent in, until the server ends the run (exit 0) or
// `stop` is set (exit 130).
int run_agent(const AgentOptions& options, const std::atomic<bool>& stop);

}  // namespace railsan::agent
