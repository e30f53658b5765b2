#pragma once
// The choice the greedy baselines share: the best of the 8 moves' scores, one of the equally best
// at random.
#include <array>

#include "base/rng.h"
#include "sim/actions.h"

namespace railsan::policy {

// `better(x, y)`: x beats y. Draws once from `rng`, among the moves no other beats.
template <class Score, class Better>
int best_move_at_random(const std::array<Score, sim::kActionCount>& scores, Better better, base::Rng& rng) {
  auto same = [&](const Score& x, const Score& y) { return !better(x, y) && !better(y, x); };
  int best = 0;
  for (int a = 1; a < sim::kActionCount; ++a)
    if (better(scores[a], scores[best])) best = a;
  std::array<int, sim::kActionCount> ties{};
  int n = 0;
  for (int a = 0; a < sim::kActionCount; ++a)
    if (same(scores[a], scores[best])) ties[n++] = a;
  return ties[rng.below(static_cast<std::uint64_t>(n))];
}

}  // namespace railsan::policy
