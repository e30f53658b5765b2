#pragma once
// What drives a robot. A policy sees exactly the paper's state (s, x): the priority map and its own
// footprint (given as its cell and radius), plus the static station map that every agent receives.
// Greedy and the paper's learners never look at the other robots (the paper's agents are anonymous
// to each other); the coordinating planners, and learners with teammate channels (`fast-mates`),
// read the team's cells, which the server publishes with every heatmap frame. Random, greedy and the planners live here; the DQN plugs into the same interface.
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "sim/actions.h"
#include "sim/station_map.h"

namespace railsan::policy {

struct Observation {
  const cv::Mat1f& priority;      // channel s
  const sim::StationMap& map;     // static obstacles
  sim::Cell self;                 // channel x: the footprint centred here...
  int footprint_radius_cells;     // ...of this radius
  int step;                       // steps taken so far in the episode
  int self_index = 0;             // this robot's index in the team (ascending agent id)
  std::span<const sim::Cell> team = {};  // every robot's cell, by index (team[self_index] == self)
  int speed_cells = 1;            // how far one action takes this robot (heterogeneous teams)
};

class Policy {
 public:
  virtual ~Policy() = default;
  // Called at every episode start with a per-agent, per-episode seed.
  virtual void reset(std::uint64_t seed) = 0;
  virtual sim::Action act(const Observation& observation) = 0;
  // After every step: this robot's reward (Eq. 2) and whether the episode ended. Learning
  // policies build their transitions from it; the baselines ignore it.
  virtual void feedback(double /*reward*/, bool /*done*/) {}
  virtual std::string_view name() const = 0;
};

// This library's policies by name (policy/registry.h: register_baselines); throws
// std::invalid_argument naming the allowed ones.
std::unique_ptr<Policy> make_policy(std::string_view name);
std::vector<std::string> policy_names();

}  // namespace railsan::policy
