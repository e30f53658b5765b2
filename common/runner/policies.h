#pragma once
// Every policy a robot can run, by name: the baselines of common/policy and the DQN of common/dqn,
// each registered once by its own library. railsan-agent and the in-process runner make their
// robots' policies here.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "policy/registry.h"

namespace railsan::runner {

const policy::PolicyRegistry& robot_policies();

// robot_policies().make(...), for one robot; throws std::invalid_argument naming the known ones.
std::unique_ptr<policy::Policy> make_robot_policy(const std::string& name, std::shared_ptr<const sim::StationMap> map,
                                                  int footprint_radius_cells, std::uint64_t seed,
                                                  const std::string& dqn_preset = "fast");
std::vector<std::string> robot_policy_names();

}  // namespace railsan::runner
