#include "policy/greedy_policy.h"

#include <array>

#include "policy/tie_break.h"
#include "sim/rules.h"

namespace railsan::policy {

void GreedyPolicy::reset(std::uint64_t seed) {
  rng_.reseed(seed);
  heading_ = -1;
}

sim::Action GreedyPolicy::act(const Observation& obs) {
  const int rows = obs.priority.rows;
  const int cols = obs.priority.cols;
  struct Score {
    double clean = -1.0;  // what the footprint would clean there
    double view = -1.0;   // priority within the view radius
    bool keeps_heading = false;
  };
  std::array<Score, sim::kActionCount> scores;
  for (int a = 0; a < sim::kActionCount; ++a) {
    sim::Cell to = obs.self;  // where the whole move ends (a fast robot goes several cells)
    for (int step = 0; step < obs.speed_cells; ++step) to = sim::apply_move(obs.map, to, static_cast<sim::Action>(a));
    Score& s = scores[a];
    s.clean = sim::cumulative_priority(obs.priority, sim::footprint_rect(to, obs.footprint_radius_cells, rows, cols));
    s.view = to == obs.self ? -1.0  // a blocked move never wins on the view
                            : sim::cumulative_priority(obs.priority, sim::footprint_rect(to, view_radius_cells_, rows, cols));
    s.keeps_heading = a == heading_ && !(to == obs.self);
  }
  auto better = [](const Score& x, const Score& y) {
    if (x.clean != y.clean) return x.clean > y.clean;
    if (x.view != y.view) return x.view > y.view;
    return x.keeps_heading && !y.keeps_heading;
  };
  heading_ = best_move_at_random(scores, better, rng_);
  return static_cast<sim::Action>(heading_);
}

}  // namespace railsan::policy
