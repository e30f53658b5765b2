#pragma once
// railsan-agent's options, declared once: `add_to` puts them on its command line, `to_argv` turns
// a set of them back into one (how `railsan run` starts each agent).
#include <cstdint>
#include <string>
#include <vector>

namespace CLI {
class App;
}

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
  // --ros2: publish this robot's goal (the cell its chosen action leads to) as a ROS 2 topic,
  // /railsan/robot_<id>/goal (docs/ros2.md), on ros_domain (-1: ROS_DOMAIN_ID, or 0).
  bool ros2 = false;
  int ros_domain = -1;

  // Every option of railsan-agent except --log-level (app::add_log_level_option).
  void add_to(CLI::App& app);
  // Just the options named in `only`, as railsan-agent shows them: for the `railsan` commands that
  // take some of the agent's options (run, train, eval). Throws std::logic_error naming an option
  // railsan-agent does not have.
  void add_to(CLI::App& app, const std::vector<std::string>& only);
  // The arguments (without the program) that parse back into these options.
  std::vector<std::string> to_argv() const;
  bool operator==(const AgentOptions&) const = default;
};

}  // namespace railsan::agent
