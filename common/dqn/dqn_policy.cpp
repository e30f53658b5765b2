#include "dqn/dqn_policy.h"

#include <algorithm>
#include <array>
#include <cstdlib>
#include <stdexcept>
#include <string_view>

#include "protocol/codec.h"
#include "sim/rules.h"

namespace railsan::dqn {

DqnPolicy::DqnPolicy(DqnConfig config, std::shared_ptr<const sim::StationMap> map, int footprint_radius_cells,
                     std::uint64_t seed, bool learn)
    : learner_(config, build_encoder(config, map, footprint_radius_cells), seed),
      learn_(learn),
      avoid_blocked_(std::getenv("RAILSAN_DQN_BLOCKED_MOVES") == nullptr ||
                     std::string_view(std::getenv("RAILSAN_DQN_BLOCKED_MOVES")) != "1") {}

void DqnPolicy::reset(std::uint64_t) {
  // The learner keeps its networks, replay and exploration schedule across episodes; only the
  // half-built transition of the last episode is dropped (it ended with feedback(done)), and so
  // are its n-step steps if it ended without one.
  last_obs_.reset();
  learner_.discard_pending();
  pending_reward_.reset();
  episode_return_ = 0.0;
}

sim::Action DqnPolicy::act(const policy::Observation& observation) {
  // The observation is the wire map, so re-quantizing it gives back the exact wire values.
  RawObservation obs{std::make_shared<const std::vector<std::uint16_t>>(protocol::quantize_priority(observation.priority)),
                     observation.self, {}};
  if (learner_.config().teammates) {
    for (std::size_t k = 0; k < observation.team.size(); ++k) {
      if (static_cast<int>(k) != observation.self_index) obs.mates.push_back(observation.team[k]);
    }
  }
  if (learn_ && last_obs_ && pending_reward_) {
    double reward = *pending_reward_;
    const DqnConfig& c = learner_.config();
    if (c.clean_bonus > 0.0) {
      reward += c.clean_bonus * cells_made_clean(*last_obs_->priority_q, observation.map.rows(), observation.map.cols(),
                                                 obs.cell, observation.footprint_radius_cells, c.clean_bonus_threshold);
    }
    learner_.observe({*last_obs_, last_action_, static_cast<float>(reward), obs, false});
  }
  pending_reward_.reset();
  // Acting without learning reads the large dense layers in half precision (the paper network's:
  // half the bytes of its memory-bound product); learning keeps them in float.
  if (half_for_learning_ != static_cast<int>(learn_)) {
    learner_.main_network().set_half_inference(!learn_);
    half_for_learning_ = static_cast<int>(learn_);
  }
  if (learn_ || !avoid_blocked_) {
    last_action_ = learner_.act(obs, learn_);
  } else {
    // A greedy robot never takes a move that the station blocks (onto an obstacle or off the
    // map): it would leave the robot, and so its observation, as they were, and the same choice
    // would come again at every step until spreading changed the map under it. A shipped team's
    // robot stood against a wall that way for the last 255 steps of a held-out episode. Learning
    // robots are left as they are (their exploring moves get them away, and their training stays
    // as recorded).
    std::array<bool, 8> allowed{};
    for (int a = 0; a < sim::kActionCount; ++a) {
      allowed[static_cast<std::size_t>(a)] =
          !(sim::apply_move(observation.map, observation.self, static_cast<sim::Action>(a)) == observation.self);
    }
    last_action_ = learner_.act(obs, false, &allowed);
  }
  last_obs_ = std::move(obs);
  return static_cast<sim::Action>(last_action_);
}

void DqnPolicy::feedback(double reward, bool done) {
  episode_return_ += reward;
  if (!done) {
    pending_reward_ = reward;
    return;
  }
  // The episode ended: the transition is terminal (no bootstrap), its s' unused.
  if (learn_ && last_obs_) learner_.observe({*last_obs_, last_action_, static_cast<float>(reward), *last_obs_, true});
  last_obs_.reset();
  pending_reward_.reset();
}

int cells_made_clean(const std::vector<std::uint16_t>& before, int rows, int cols, sim::Cell at, int radius,
                     double threshold) {
  if (before.size() != static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols)) {
    throw std::invalid_argument("cells_made_clean: the map does not have rows x cols cells");
  }
  int n = 0;
  for (int r = std::max(0, at.row - radius); r <= std::min(rows - 1, at.row + radius); ++r) {
    for (int c = std::max(0, at.col - radius); c <= std::min(cols - 1, at.col + radius); ++c) {
      n += before[static_cast<std::size_t>(r) * cols + c] / protocol::kPriorityScale > threshold ? 1 : 0;
    }
  }
  return n;
}

void register_policy(policy::PolicyRegistry& registry) {
  registry.add({"dqn", true, [](const policy::PolicyContext& c) -> std::unique_ptr<policy::Policy> {
                  return std::make_unique<DqnPolicy>(preset(c.dqn_preset), c.map, c.footprint_radius_cells, c.seed);
                }});
}

}  // namespace railsan::dqn
