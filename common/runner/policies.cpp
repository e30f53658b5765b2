#include "runner/policies.h"

#include "dqn/dqn_policy.h"

namespace railsan::runner {

const policy::PolicyRegistry& robot_policies() {
  static const policy::PolicyRegistry registry = [] {
    policy::PolicyRegistry r;
    policy::register_baselines(r);
    dqn::register_policy(r);
    return r;
  }();
  return registry;
}

std::unique_ptr<policy::Policy> make_robot_policy(const std::string& name, std::shared_ptr<const sim::StationMap> map,
                                                  int footprint_radius_cells, std::uint64_t seed,
                                                  const std::string& dqn_preset) {
  return robot_policies().make(name, {std::move(map), footprint_radius_cells, seed, dqn_preset});
}

std::vector<std::string> robot_policy_names() { return robot_policies().names(); }

}  // namespace railsan::runner
