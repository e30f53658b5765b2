#include "policy/policy.h"

#include <stdexcept>

#include "policy/greedy_policy.h"
#include "policy/random_policy.h"

namespace railsan::policy {

std::vector<std::string> policy_names() { return {"random", "greedy"}; }

std::unique_ptr<Policy> make_policy(std::string_view name) {
  if (name == "random") return std::make_unique<RandomPolicy>();
  if (name == "greedy") return std::make_unique<GreedyPolicy>();
  throw std::invalid_argument("unknown policy '" + std::string(name) + "' (available: random, greedy)");
}

}  // namespace railsan::policy
