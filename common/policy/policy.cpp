#include "policy/policy.h"

#include <algorithm>
#include <stdexcept>

#include "policy/greedy_policy.h"
#include "policy/lookahead_policy.h"
#include "policy/planner_policy.h"
#include "policy/random_policy.h"
#include "policy/registry.h"
#include "policy/sweep_policy.h"

namespace railsan::policy {

void PolicyRegistry::add(PolicyKind kind) {
  const bool taken = std::any_of(kinds_.begin(), kinds_.end(), [&](const PolicyKind& k) { return k.name == kind.name; });
  if (taken) throw std::logic_error("policy '" + kind.name + "' is registered twice");
  kinds_.push_back(std::move(kind));
}

const PolicyKind& PolicyRegistry::at(std::string_view name) const {
  for (const PolicyKind& k : kinds_) {
    if (k.name == name) return k;
  }
  std::string available;
  for (const PolicyKind& k : kinds_) available += (available.empty() ? "" : ", ") + k.name;
  throw std::invalid_argument("unknown policy '" + std::string(name) + "' (available: " + available + ")");
}

std::vector<std::string> PolicyRegistry::names() const {
  std::vector<std::string> names;
  for (const PolicyKind& k : kinds_) names.push_back(k.name);
  return names;
}

namespace {
template <class P>
PolicyKind baseline(std::string name) {
  return {std::move(name), false, [](const PolicyContext&) -> std::unique_ptr<Policy> { return std::make_unique<P>(); }};
}

const PolicyRegistry& baselines() {
  static const PolicyRegistry registry = [] {
    PolicyRegistry r;
    register_baselines(r);
    return r;
  }();
  return registry;
}
}  // namespace

void register_baselines(PolicyRegistry& registry) {
  registry.add(baseline<RandomPolicy>("random"));
  registry.add(baseline<GreedyPolicy>("greedy"));
  registry.add(baseline<PlannerPolicy>("planner"));
  registry.add(baseline<SweepPolicy>("sweep"));
  registry.add(baseline<LookaheadPolicy>("lookahead"));
}

std::vector<std::string> policy_names() { return baselines().names(); }

std::unique_ptr<Policy> make_policy(std::string_view name) { return baselines().make(name, {}); }

}  // namespace railsan::policy
