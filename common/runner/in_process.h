#pragma once
// Drives episodes of the simulation with one policy per robot, all in this process. It is the
// reference that the distributed runtime must reproduce step for step, and what `railsan run`
// uses until the DDS runtime exists.
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "policy/policy.h"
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

// A robot's policy by name: the baselines of common/policy, or "dqn" (a learner of its own,
// seeded per robot, learning online). Throws std::invalid_argument naming the known ones.
std::unique_ptr<policy::Policy> make_robot_policy(const std::string& name, std::shared_ptr<const sim::StationMap> map,
                                                  int footprint_radius_cells, std::uint64_t seed,
                                                  const std::string& dqn_preset = "fast");
std::vector<std::string> robot_policy_names();
// The seed of agent `agent_id`'s policy, from the seed of the first episode it plays: the same in
// one process and in a railsan-agent, so that learning runs agree between the runtimes too.
std::uint64_t learner_seed(std::uint64_t first_episode_seed, std::uint32_t agent_id);

// Robot k's footprint radius: its body's, or the config's.
int footprint_of(const RunOptions& options, int robot);

// Every robot's next action: each policy sees the priority map as it crosses the wire (16-bit,
// protocol::observed_priority) and its own cell, exactly as a railsan-agent process does.
std::vector<sim::Action> act_all(const sim::Episode& episode, std::vector<std::unique_ptr<policy::Policy>>& policies);

// The seed of episode e (1-based) of a run: the same across team sizes and policies, so that every
// team is measured on the same clusters.
std::uint64_t episode_seed(std::uint64_t run_seed, int episode);
// The seed of agent k's policy in an episode.
std::uint64_t agent_seed(std::uint64_t episode_seed, int agent);

struct RunResult {
  std::vector<runlog::EpisodeRow> episodes;
  bool interrupted = false;
};

// Runs the episodes; writes rows and frames to `folder` when given; calls `on_step` after every
// step; stops after the current step once `stop` becomes true.
RunResult run_in_process(const RunOptions& options, runlog::RunFolder* folder,
                         const std::function<void(const Progress&)>& on_step, const std::atomic<bool>* stop);

// The same with the caller's policies (one per robot), which keep what they learned: train with
// one call, then evaluate with another.
RunResult run_in_process(const RunOptions& options, runlog::RunFolder* folder,
                         const std::function<void(const Progress&)>& on_step, const std::atomic<bool>* stop,
                         std::vector<std::unique_ptr<policy::Policy>>& policies);

// summary.json: the configuration and the aggregate figures.
nlohmann::json summarize(const RunOptions& options, const RunResult& result);

}  // namespace railsan::runner
