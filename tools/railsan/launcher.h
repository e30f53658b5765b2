#pragma once
// `railsan run` over DDS: starts railsan-server and one railsan-agent per robot on this host, shows
// the server's progress, forwards Ctrl-C and leaves no process or shared-memory segment behind.
#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "agent_options.h"
#include "dashboard_options.h"
#include "server_options.h"
#include "sim/episode.h"
#include "wifi_options.h"

namespace CLI {
class App;
}

namespace railsan::cli {

// How the processes of a run find each other: shared memory on one host, UDP, or a Fast DDS
// Discovery Server the launcher starts.
enum class Transport { shm, udp, discovery };
std::string_view to_string(Transport t);
Transport parse_transport(std::string_view text);  // throws std::invalid_argument naming the choices

// How the processes of a run meet: declared once here for `railsan run`, `train`, `eval` and
// `experiment`.
struct DdsOptions {
  Transport transport = Transport::shm;
  int domain = -1;  // -1: pick one at random
  // DDS-Security (docs/security.md): the folder of deploy/security/make-pki.sh; every process runs
  // as its identity there (server, agent-<k>, wifi). Empty: no security.
  std::string security_dir;

  void add_to(CLI::App& app);
  // The arguments that parse back into these options (for the round-trip tests).
  std::vector<std::string> to_argv() const;
  bool operator==(const DdsOptions&) const = default;
};

// railsan-wifi's options in a run before the user's: a simulated day, 15 times faster than real.
wifi::WifiOptions run_wifi_defaults();

struct LaunchOptions {
  // What the server runs (map, config, episodes, seed, run folder, frames, mode, crowd, ...). The
  // launcher sets its domain, its agent count (--agents, --max-agents), --progress and --security.
  server::ServerOptions server;
  // What every agent runs (policy, preset, team folders, evaluation). The launcher sets its id,
  // domain, body and --security.
  agent::AgentOptions agent;
  int robots = 8;
  DdsOptions dds;
  std::string log_level = "info";
  // One body per robot (heterogeneous teams); empty: every robot has the config's footprint, speed 1.
  std::vector<sim::RobotBody> bodies;
  // With server.crowd wifi: what the railsan-wifi process beside the server publishes
  // (docs/wifi.md): a recording replayed or, by default, the simulated crowd of 8 to 24 h at 15
  // station seconds per wall second. The launcher sets its map, seed, domain and report.
  wifi::WifiOptions wifi = run_wifi_defaults();
  // --dashboard [PORT]: a railsan-dashboard beside the run on this TCP port (0: a free one); it
  // prints its URL. -1: none.
  int dashboard_port = -1;
};

// `--dashboard [PORT]` on a command that launches a run (run, train, eval).
void add_dashboard_option(CLI::App& cmd, LaunchOptions& launch);

// The options each child of a run is started with, on DDS domain `domain` (the launcher writes
// them with to_argv()).
server::ServerOptions server_options_for(const LaunchOptions& options, int domain);
agent::AgentOptions agent_options_for(const LaunchOptions& options, int robot, int domain);
wifi::WifiOptions wifi_options_for(const LaunchOptions& options, int domain);
dashboard::DashboardOptions dashboard_options_for(const LaunchOptions& options, int domain);

struct LaunchProgress {
  int episode = 0, episodes = 0, step = 0, max_steps = 0;
  double clean_fraction = 0.0, total_reward = 0.0;
};

// Returns the server's exit status (0 done, 130 interrupted, other: failure).
int launch_distributed(const LaunchOptions& options, const std::atomic<bool>& stop,
                       const std::function<void(const LaunchProgress&)>& on_progress);

// Parses one "progress E EPISODES STEP MAX CLEAN REWARD" line of railsan-server --progress.
bool parse_progress_line(const std::string& line, LaunchProgress& out);

}  // namespace railsan::cli
