#include "policy/sweep_policy.h"

#include <algorithm>
#include <cmath>

namespace railsan::policy {

std::vector<ColumnRange> split_into_strips(const sim::StationMap& map, int strips) {
  const int cols = map.cols();
  // free_before[c]: free cells in columns [0, c).
  std::vector<int> free_before(static_cast<std::size_t>(cols) + 1, 0);
  for (int c = 0; c < cols; ++c) free_before[c + 1] = free_before[c] + cv::countNonZero(map.free.col(c));
  const double total = free_before[cols];

  std::vector<ColumnRange> out;
  int begin = 0;
  for (int i = 1; i < strips; ++i) {
    const double goal = total * i / strips;
    // Leave at least one column for this strip and for each strip after it, when there are enough.
    const int lo = std::min(begin + 1, cols);
    const int hi = std::max(lo, cols - (strips - i));
    int end = lo;
    for (int c = lo + 1; c <= hi; ++c)
      if (std::abs(free_before[c] - goal) < std::abs(free_before[end] - goal)) end = c;
    out.push_back({begin, end});
    begin = end;
  }
  out.push_back({begin, cols});
  return out;
}

std::vector<sim::Cell> sweep_waypoints(const sim::StationMap& map, ColumnRange strip, int footprint_radius_cells) {
  const int r = footprint_radius_cells;
  const int side = 2 * r + 1;
  const int lanes = (map.rows() + side - 1) / side;
  // The lanes' footprints cover lanes * side rows, `overhang` more than the map has: split it
  // between the top and the bottom edge (it is at most 2r, so every lane stays on the map).
  const int overhang = lanes * side - map.rows();
  const int first_lane_row = r - overhang / 2;
  int lo = strip.begin + r;
  int hi = strip.end - 1 - r;
  if (lo > hi) lo = hi = (strip.begin + strip.end - 1) / 2;

  std::vector<sim::Cell> out;
  bool left_to_right = true;
  for (int lane = 0; lane < lanes; ++lane) {
    const int row = first_lane_row + lane * side;
    const std::size_t lane_start = out.size();
    for (int c = lo; c <= hi; ++c)
      if (map.is_free({row, c})) out.push_back({row, c});
    if (out.size() == lane_start) continue;  // an empty lane does not turn the robot round
    if (!left_to_right) std::reverse(out.begin() + static_cast<std::ptrdiff_t>(lane_start), out.end());
    left_to_right = !left_to_right;
  }
  return out;
}

void SweepPolicy::reset(std::uint64_t seed) {
  rng_.reseed(seed);
  heading_ = -1;
  planned_ = false;  // a new episode may bring another station
  next_ = 0;
}

void SweepPolicy::plan(const Observation& obs, const PlanKey& key) {
  key_ = key;
  planned_ = true;
  next_ = 0;
  // The robot never leaves the part of the station it stands in, so what it cannot reach now it
  // never will: drop those waypoints once instead of testing them every step.
  reachable_.compute(obs.map, std::span(&obs.self, 1));
  auto reachable_waypoints = [&](ColumnRange strip) {
    std::vector<sim::Cell> w = sweep_waypoints(obs.map, strip, key.footprint_radius_cells);
    std::erase_if(w, [&](sim::Cell c) { return !reachable_.reaches(c); });
    return w;
  };
  waypoints_ = reachable_waypoints(split_into_strips(obs.map, key.team_size)[key.self_index]);
  if (waypoints_.empty()) waypoints_ = reachable_waypoints({0, obs.map.cols()});
}

sim::Action SweepPolicy::act(const Observation& obs) {
  PlanKey key{obs.map.rows(), obs.map.cols(), static_cast<int>(obs.team.size()), obs.self_index,
              obs.footprint_radius_cells};
  if (obs.self_index < 0 || obs.self_index >= key.team_size) {  // no (usable) team: sweep alone
    key.team_size = 1;
    key.self_index = 0;
  }
  if (!planned_ || !(key == key_) || !reachable_.reaches(obs.self)) plan(obs, key);

  const std::size_t n = waypoints_.size();
  auto skip_reached = [&] {
    while (next_ < n && waypoints_[next_] == obs.self) ++next_;
  };
  skip_reached();
  if (next_ == n) {  // the sweep is done: start again
    next_ = 0;
    skip_reached();
  }
  if (next_ == n) return grid::wander(obs.map, obs.self, heading_, rng_);  // nothing to go to

  paths_.compute(obs.map, std::span(&waypoints_[next_], 1), obs.self);
  const std::optional<sim::Action> step = paths_.first_step_from(obs.self);
  if (!step) return grid::wander(obs.map, obs.self, heading_, rng_);
  heading_ = static_cast<int>(*step);
  return *step;
}

}  // namespace railsan::policy
