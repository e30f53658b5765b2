#pragma once
// Policies by name, so that adding one is one registration: the agent, the in-process runner, the
// CLIs' --policy choices and the conformance test (tests/policy_conformance_test.cpp) all read the
// same registry. A library registers its own kinds (policy: the baselines; dqn: the learner).
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "policy/policy.h"
#include "sim/station_map.h"

namespace railsan::policy {

// What a policy may need when it is made. The baselines need nothing (they take their seed at
// every reset()); a learner is made once per robot and keeps learning across episodes.
struct PolicyContext {
  std::shared_ptr<const sim::StationMap> map;
  int footprint_radius_cells = 1;
  std::uint64_t seed = 0;           // a learner's own seed (sim::learner_seed)
  std::string dqn_preset = "fast";  // a learner's hyperparameter preset
};

struct PolicyKind {
  std::string name;
  bool learns = false;  // changes with what it is fed back, so only a fixed policy replays exactly
  std::function<std::unique_ptr<Policy>(const PolicyContext&)> make;
};

class PolicyRegistry {
 public:
  // Throws std::logic_error when the name is taken.
  void add(PolicyKind kind);
  // Throws std::invalid_argument naming the registered ones.
  const PolicyKind& at(std::string_view name) const;
  std::unique_ptr<Policy> make(std::string_view name, const PolicyContext& context) const {
    return at(name).make(context);
  }
  // In registration order.
  std::vector<std::string> names() const;
  const std::vector<PolicyKind>& kinds() const { return kinds_; }

 private:
  std::vector<PolicyKind> kinds_;
};

// This library's policies: random, greedy, planner, sweep, lookahead.
void register_baselines(PolicyRegistry& registry);

}  // namespace railsan::policy
