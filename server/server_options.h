#pragma once
// railsan-server's options, declared once: `add_to` puts them on its command line, `to_argv` turns
// a set of them back into one (how `railsan run` starts the server).
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace CLI {
class App;
}

namespace railsan::server {

// lockstep: every step waits for every agent's action; realtime: a fixed tick.
enum class Mode { lockstep, realtime };
// sim: the crowd is the config's (clusters.*, crowd.*); wifi: it is what railsan-wifi observes
// (railsan/clusters), folded into the heatmap at step 0 and every crowd.update_period_steps.
enum class CrowdKind { sim, wifi };

std::string_view to_string(Mode m);
std::string_view to_string(CrowdKind c);
// Throw std::invalid_argument naming the allowed values.
Mode parse_mode(std::string_view text);
CrowdKind parse_crowd_kind(std::string_view text);

struct ServerOptions {
  int domain = 0;
  std::string map_path;
  std::string config_path;
  std::vector<std::string> overrides;
  int min_agents = 1;          // wait for this many agents before the first episode
  int episodes = 1;
  int first_episode = 1;       // episode numbers (and seeds) continue from here: a resumed training
  std::uint64_t seed = 1;
  std::string out;
  bool force = false;
  int frame_every_steps = 10;
  int cell_px = 4;
  Mode mode = Mode::lockstep;
  int action_timeout_ms = 2000;   // lockstep: how long a step waits for a silent agent
  int tick_ms = 100;              // realtime: the fixed step period
  int join_timeout_s = 60;        // how long to wait for min_agents
  // Lockstep: more than this fraction of the steps without every robot's action fails the run
  // (exit status kStatusMissingActions), even though its episodes are written.
  double max_missing_fraction = 0.05;
  // Heatmap frames and each agent's results the writers keep for a reader that lags (0: the QoS
  // table's 2 and 1). An observer that must get every sample asks for more (docs/dds.md).
  int keep_samples = 0;
  int max_agents = 0;             // agents alive at once; a hello beyond is refused (0: no limit)
  bool progress = false;          // machine-readable progress lines on stdout (for `railsan run`)
  CrowdKind crowd = CrowdKind::sim;
  std::string heartbeat;  // a file rewritten every second while the server runs (health checks)
  // The state (episode, step, heatmap, robots, crowd, counters) goes to <out>/server-state.bin at
  // every episode start and end and every persist_every steps (0: never). With resume, a server
  // whose run folder holds a state of this run goes on from there.
  int persist_every = 10;
  bool resume = false;
  // DDS-Security (docs/security.md): the folder of deploy/security/make-pki.sh; the server runs as
  // its identity "server". Empty: no security.
  std::string security_dir;
  // --ros2: also publish the map, the heatmap and the robots as ROS 2 topics (docs/ros2.md), on
  // ros_domain (-1: ROS_DOMAIN_ID, or 0), beside railsan's own domain and transport.
  bool ros2 = false;
  int ros_domain = -1;

  // Every option of railsan-server except --log-level (app::add_log_level_option).
  void add_to(CLI::App& app);
  // Just the options named in `only`, as railsan-server shows them: for the `railsan` commands
  // that take some of the server's options (run, train, eval). Throws std::logic_error naming an
  // option railsan-server does not have.
  void add_to(CLI::App& app, const std::vector<std::string>& only);
  // The arguments (without the program) that parse back into these options.
  std::vector<std::string> to_argv() const;
  bool operator==(const ServerOptions&) const = default;
};

}  // namespace railsan::server
