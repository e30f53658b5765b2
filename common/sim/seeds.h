#pragma once
// Where every seed of a run comes from, in one place: the in-process runner, railsan-server and
// railsan-agent derive them alike, so that both runtimes play the same episodes.
#include <cstdint>

#include "base/rng.h"

namespace railsan::sim {

// The seed of episode e (1-based) of a run: the same across team sizes and policies, so that every
// team is measured on the same clusters.
constexpr std::uint64_t episode_seed(std::uint64_t run_seed, int episode) {
  return base::derive_seed(run_seed, static_cast<std::uint64_t>(episode));
}

// The seed of agent k's policy in an episode (Policy::reset).
constexpr std::uint64_t agent_seed(std::uint64_t episode_seed_value, int agent) {
  return base::derive_seed(episode_seed_value, 1'000'000 + static_cast<std::uint64_t>(agent));
}

// The seed of agent `agent_id`'s learner, from the seed of the first episode it plays: the same in
// one process and in a railsan-agent, so that learning runs agree between the runtimes too.
constexpr std::uint64_t learner_seed(std::uint64_t first_episode_seed, std::uint32_t agent_id) {
  return base::derive_seed(first_episode_seed, 3'000'000 + static_cast<std::uint64_t>(agent_id));
}

}  // namespace railsan::sim
