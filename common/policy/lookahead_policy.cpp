#include "policy/lookahead_policy.h"

#include <array>

#include "policy/tie_break.h"
#include "sim/rules.h"

namespace railsan::policy {
void LookaheadPolicy::reset(std::uint64_t seed) {
  rng_.reseed(seed);
  heading_ = -1;
}

LookaheadPolicy::Gain LookaheadPolicy::clean_along(const Observation& obs, cv::Mat1f& priority,
                                                   const std::vector<sim::Cell>& path,
                                                   std::vector<std::pair<cv::Rect, cv::Mat1f>>& saved) const {
  Gain g;
  for (const sim::Cell& c : path) {
    const cv::Rect r = sim::footprint_rect(c, obs.footprint_radius_cells, priority.rows, priority.cols);
    cv::Mat1f part = priority(r);
    saved.emplace_back(r, part.clone());
    for (int y = 0; y < part.rows; ++y) {
      float* row = part[y];
      for (int x = 0; x < part.cols; ++x) {
        if (row[x] > clean_threshold_) g.cells += 1.0;
        g.priority += row[x];
        row[x] = 0.0f;
      }
    }
  }
  return g;
}

LookaheadPolicy::Gain LookaheadPolicy::gain_of(const Observation& obs, cv::Mat1f& priority, sim::Cell at,
                                               sim::Action action, int depth, std::vector<sim::Cell>& path) const {
  path.clear();
  sim::append_move_path(obs.map, at, action, obs.speed_cells, path);
  std::vector<std::pair<cv::Rect, cv::Mat1f>> saved;
  Gain g = clean_along(obs, priority, path, saved);
  const Gain rest = best_from(obs, priority, path.empty() ? at : path.back(), depth - 1);
  g.cells += rest.cells;
  g.priority += rest.priority;
  for (auto it = saved.rbegin(); it != saved.rend(); ++it) it->second.copyTo(priority(it->first));
  return g;
}

LookaheadPolicy::Gain LookaheadPolicy::best_from(const Observation& obs, cv::Mat1f& priority, sim::Cell at,
                                                 int depth) const {
  Gain best;
  if (depth == 0) return best;
  std::vector<sim::Cell> path;
  for (int a = 0; a < sim::kActionCount; ++a) {
    const Gain g = gain_of(obs, priority, at, static_cast<sim::Action>(a), depth, path);
    if (g.beats(best)) best = g;
  }
  return best;
}

sim::Action LookaheadPolicy::act(const Observation& obs) {
  cv::Mat1f priority = obs.priority.clone();
  struct Score {
    Gain gain;
    double view = -1.0;
    bool keeps_heading = false;
  };
  std::array<Score, sim::kActionCount> scores;
  std::vector<sim::Cell> path;
  for (int a = 0; a < sim::kActionCount; ++a) {
    Score& s = scores[a];
    s.gain = gain_of(obs, priority, obs.self, static_cast<sim::Action>(a), depth_, path);
    s.view = path.empty() ? -1.0  // a blocked move never wins on the view
                          : sim::cumulative_priority(obs.priority, sim::footprint_rect(path.back(), view_radius_cells_,
                                                                                       obs.priority.rows, obs.priority.cols));
    s.keeps_heading = a == heading_ && !path.empty();
  }
  auto better = [](const Score& x, const Score& y) {
    if (!(x.gain == y.gain)) return x.gain.beats(y.gain);
    if (x.view != y.view) return x.view > y.view;
    return x.keeps_heading && !y.keeps_heading;
  };
  heading_ = best_move_at_random(scores, better, rng_);
  return static_cast<sim::Action>(heading_);
}

}  // namespace railsan::policy
