#pragma once
// A team of robots driven from C++ on an environment's episode: a registered fixed policy (random,
// greedy, planner, sweep, lookahead) or a trained team's learners read from their checkpoints and
// acting greedily, as `railsan eval` plays them. Each robot sees what it would see as a
// railsan-agent (runner::act_all), so a seeded episode driven by a team is the command line's.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "env/env_core.h"
#include "policy/policy.h"

namespace railsan::py {

class PolicyTeam {
 public:
  // A fixed policy by name for every robot of env's spec; throws std::invalid_argument naming the
  // registered ones, or saying that a learning kind (dqn) is not a fixed policy.
  static PolicyTeam fixed(const std::string& name, const env::EnvSpec& spec);
  // Robot k's learner from agent-<k>.ckpt in `dir`, of `preset`, greedy and not learning. Throws
  // checkpoint::CheckpointError naming the file, std::invalid_argument when the team does not fit.
  static PolicyTeam trained(const std::filesystem::path& dir, const std::string& preset, const env::EnvSpec& spec);

  // Every robot's action for the environment's current state. A policy restarts (Policy::reset,
  // with sim::agent_seed of the episode's seed) whenever the environment has begun a new episode
  // since the last call. Throws std::invalid_argument when env is not the team's size or station,
  // std::logic_error before env's first reset.
  std::vector<int> act(const env::EnvCore& env);

  PolicyTeam(PolicyTeam&&) = default;
  PolicyTeam& operator=(PolicyTeam&&) = default;
  PolicyTeam(const PolicyTeam&) = delete;
  PolicyTeam& operator=(const PolicyTeam&) = delete;

  const std::string& name() const { return name_; }
  int robots() const { return static_cast<int>(policies_.size()); }

 private:
  PolicyTeam(std::string name, const env::EnvSpec& spec) : name_(std::move(name)), map_(spec.map) {}
  std::string name_;
  std::shared_ptr<const sim::StationMap> map_;
  std::vector<std::unique_ptr<policy::Policy>> policies_;
  const env::EnvCore* bound_ = nullptr;
  std::uint64_t serial_ = 0;
};

}  // namespace railsan::py
