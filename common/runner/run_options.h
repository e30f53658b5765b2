#pragma once
// What a run is asked to do and what it gave: shared by the in-process runner and railsan-server,
// which write the same run folder (runner/recorder.h, runner/summary.h) for the same play.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "runlog/run_folder.h"
#include "sim/episode.h"
#include "sim/sim_config.h"

namespace railsan::runner {

struct RunOptions {
  std::shared_ptr<const sim::StationMap> map;
  std::string map_path;  // for the summary
  sim::SimConfig config;
  int robots = 8;
  std::string policy = "greedy";
  int episodes = 1;
  std::uint64_t seed = 1;
  int frame_every_steps = 10;  // 0: only the first and last frame of each episode
  std::string dqn_preset = "fast";  // for --policy dqn
  int cell_px = 4;
  std::vector<sim::RobotBody> bodies;  // one per robot (heterogeneous teams); empty: the paper's robots
};

struct Progress {
  int episode = 0;  // 1-based
  int episodes = 0;
  int step = 0;
  int max_steps = 0;
  double clean_fraction = 0.0;
  double total_reward = 0.0;
};

struct RunResult {
  std::vector<runlog::EpisodeRow> episodes;
  bool interrupted = false;
};

// Robot k's footprint radius: its body's, or the config's.
inline int footprint_of(const RunOptions& options, int robot) {
  return options.bodies.empty() ? options.config.cleaning.footprint_radius_cells
                                : options.bodies.at(static_cast<std::size_t>(robot)).footprint_radius_cells;
}

}  // namespace railsan::runner
