#pragma once
// A robot driven by its own DqnLearner, behind the common policy interface: it learns online from
// the rewards fed back after each step (or only acts greedily in evaluation).
#include <memory>
#include <optional>

#include "dqn/learner.h"
#include "policy/policy.h"
#include "policy/registry.h"

namespace railsan::dqn {

class DqnPolicy final : public policy::Policy {
 public:
  DqnPolicy(DqnConfig config, std::shared_ptr<const sim::StationMap> map, int footprint_radius_cells,
            std::uint64_t seed, bool learn = true);
  void reset(std::uint64_t seed) override;
  sim::Action act(const policy::Observation& observation) override;
  void feedback(double reward, bool done) override;
  std::string_view name() const override { return "dqn"; }

  DqnLearner& learner() { return learner_; }
  bool learning() const { return learn_; }
  void set_learning(bool learn) { learn_ = learn; }
  double episode_return() const { return episode_return_; }

 private:
  DqnLearner learner_;
  bool learn_;
  // Whether a greedy robot is kept from blocked moves (act); RAILSAN_DQN_BLOCKED_MOVES=1 in the
  // environment lets it take them, as before the guard (to measure what the guard changes).
  bool avoid_blocked_;
  int half_for_learning_ = -1;  // the learn_ that set_half_inference was last set for
  std::optional<RawObservation> last_obs_;  // s of the transition being completed
  int last_action_ = 0;
  std::optional<double> pending_reward_;    // r, waiting for s'
  double episode_return_ = 0.0;
};

// The cells of the square footprint of `radius` around `at` (clipped to the rows x cols map) whose
// priority in the quantized map `before` is above `threshold`: what a robot that moved to `at`
// made clean (cleaning zeroes its footprint). The count bonus's count (DqnConfig::clean_bonus).
int cells_made_clean(const std::vector<std::uint16_t>& before, int rows, int cols, sim::Cell at, int radius,
                     double threshold);

// Registers "dqn": a DqnPolicy of the context's preset, learning online from the context's seed.
void register_policy(policy::PolicyRegistry& registry);

}  // namespace railsan::dqn
