#pragma once
// `railsan run` over DDS: starts railsan-server and one railsan-agent per robot on this host, shows
// the server's progress, forwards Ctrl-C and leaves no process or shared-memory segment behind.
#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "sim/episode.h"

namespace railsan::cli {

// What railsan-wifi publishes in a `--crowd wifi` run: a recording replayed, or the simulated crowd.
struct WifiSource {
  std::string recording;          // a CSV or Meraki-style JSON file; empty: the simulated crowd
  std::string station;            // station file (the WiFi frame, the places); empty: the map's wifi.yaml
  double from_h = 8.0, to_h = 24.0;  // simulated crowd: hours after midnight
  double scale = 1.0;             // simulated crowd: visitors per hour, as a share of the default profile
  double speed = 15.0;            // station seconds per wall second (0: as fast as possible)
  double update_s = 15.0;         // station seconds between updates
};

struct LaunchOptions {
  std::string map_path;
  std::string config_path;
  std::vector<std::string> overrides;
  int robots = 8;
  std::string policy = "greedy";
  std::string dqn_preset = "fast";
  int episodes = 1;
  std::uint64_t seed = 1;
  std::string out;
  bool force = false;
  int frame_every_steps = 10;
  int cell_px = 4;
  std::string transport = "shm";  // shm | udp | discovery
  int domain = -1;                // -1: pick one at random
  std::string mode = "lockstep";
  int action_timeout_ms = 2000;
  int tick_ms = 100;
  std::string log_level = "info";
  int first_episode = 1;
  // dqn agents: the team folder to load from and to save to (either may be empty), how often to
  // save, whether to save the replay at the end, and evaluation (greedy, no learning).
  std::string load_dir;
  std::string save_dir;
  int checkpoint_every = 10;
  bool save_replay = false;
  bool eval = false;
  // One body per robot (heterogeneous teams); empty: every robot has the config's footprint, speed 1.
  std::vector<sim::RobotBody> bodies;
  // The crowd: sim (the config's clusters) or wifi (a railsan-wifi process beside the server, whose
  // observed clusters the server folds in; see docs/wifi.md).
  std::string crowd = "sim";
  WifiSource wifi;
  // DDS-Security (docs/security.md): the folder of deploy/security/make-pki.sh; every process runs
  // as its identity there (server, agent-<k>, wifi). Empty: no security.
  std::string security_dir;
};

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
