#include "policy/policy.h"

#include <stdexcept>

#include "policy/greedy_policy.h"
#include "policy/planner_policy.h"
#include "policy/random_policy.h"
#include "policy/sweep_policy.h"

namespace railsan::policy {

std::vector<std::string> policy_names() { return {"random", "greedy", "planner", "sweep"}; }

std::unique_ptr<Policy> make_policy(std::string_view name) {
  if (name == "random") return std::make_unique<RandomPolicy>();
  if (name == "greedy") return std::make_unique<GreedyPolicy>();
  if (name == "planner") return std::make_unique<PlannerPolicy>();
  if (name == "sweep") return std::make_unique<SweepPolicy>();
  std::string available;
  for (const std::string& n : policy_names()) available += (available.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown policy '" + std::string(name) + "' (available: " + available + ")");
}

}  // namespace railsan::policy
