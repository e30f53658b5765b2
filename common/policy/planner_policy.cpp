#include "policy/planner_policy.h"

#include <opencv2/imgproc.hpp>

#include "sim/rules.h"

namespace railsan::policy {

void PlannerPolicy::reset(std::uint64_t seed) {
  rng_.reseed(seed);
  heading_ = -1;
}

void PlannerPolicy::survey_regions(const Observation& obs) {
  const int rows = obs.priority.rows;
  const int cols = obs.priority.cols;
  const int radius = obs.footprint_radius_cells;
  // Eq. (1) at every cell at once: an unnormalised box filter with zeros beyond the edge is the
  // footprint clipped to the map. In double, where the sum of a footprint's floats is exact (short
  // of magnitudes 2^29 apart), so that equal footprints compare equal for the tie-breaks below.
  cv::boxFilter(obs.priority, footprint_priority_, CV_64F, cv::Size(2 * radius + 1, 2 * radius + 1),
                cv::Point(-1, -1), false, cv::BORDER_CONSTANT);

  const int side = block_side_cells(radius);
  const int blocks_across = (cols + side - 1) / side;
  const int blocks = blocks_across * ((rows + side - 1) / side);
  blocks_.assign(static_cast<std::size_t>(blocks), Region{});
  block_of_col_.resize(static_cast<std::size_t>(cols));  // no division per cell in the scan
  for (int c = 0; c < cols; ++c) block_of_col_[c] = c / side;
  // Row by row over the whole map visits each block's cells in row-major order, so the strict
  // comparisons keep the first of equal cells.
  for (int r = 0; r < rows; ++r) {
    const unsigned char* free = obs.map.free.ptr(r);
    const float* own = obs.priority[r];
    const double* clean = footprint_priority_[r];
    const int block_row = (r / side) * blocks_across;
    for (int c = 0; c < cols; ++c) {
      if (free[c] == 0) continue;
      const int k = block_row + block_of_col_[c];
      Region& region = blocks_[k];
      region.value += own[c];
      if (clean[c] > region.target_clean ||
          (clean[c] == region.target_clean && own[c] > obs.priority(region.target.row, region.target.col))) {
        region.target = {r, c};
        region.target_clean = clean[c];
      }
    }
  }
  regions_.clear();
  for (const Region& region : blocks_)
    if (region.value > 0.0) regions_.push_back(region);
}

int PlannerPolicy::best_region(bool skip_claimed) const {
  int best = -1;
  double best_score = 0.0;
  for (int k = 0; k < static_cast<int>(regions_.size()); ++k) {
    if (skip_claimed && claimed_[k]) continue;
    const int steps = paths_.steps_to(regions_[k].target);
    if (steps == grid::kUnreachable) continue;
    const double score = regions_[k].value / (1.0 + steps);
    if (best < 0 || score > best_score) {  // strict: ties keep the earlier block
      best = k;
      best_score = score;
    }
  }
  return best;
}

sim::Action PlannerPolicy::act(const Observation& obs) {
  survey_regions(obs);
  if (regions_.empty()) return grid::wander(obs.map, obs.self, heading_, rng_);

  // A caller that does not publish the team (or an inconsistent one) leaves this robot alone.
  int self = obs.self_index;
  if (self >= 0 && self < static_cast<int>(obs.team.size())) {
    team_.assign(obs.team.begin(), obs.team.end());
  } else {
    team_.assign(1, obs.self);
    self = 0;
  }
  team_[self] = obs.self;

  // The claims of the robots before this one, exactly as each of them computes its own; the
  // robots after it cannot change what it gets, so they are not planned.
  claimed_.assign(regions_.size(), false);
  int mine = -1;
  for (int i = 0; i <= self; ++i) {
    paths_.compute(obs.map, std::span(&team_[i], 1));
    int pick = best_region(true);
    if (i == self && pick < 0) pick = best_region(false);
    if (pick >= 0) claimed_[pick] = true;
    if (i == self) mine = pick;
  }
  if (mine < 0) return grid::wander(obs.map, obs.self, heading_, rng_);  // all priority is out of reach

  const sim::Cell target = regions_[mine].target;
  std::optional<sim::Action> step;
  if (target == obs.self) {
    // Cleaning happens where a move ends, so from the best cell the best move is the neighbour
    // whose footprint holds the most.
    double most = -1.0;
    for (int a = 0; a < sim::kActionCount; ++a) {
      const sim::Cell to = sim::apply_move(obs.map, obs.self, static_cast<sim::Action>(a));
      if (to == obs.self) continue;
      const double clean = footprint_priority_(to.row, to.col);
      if (clean > most) {
        most = clean;
        step = static_cast<sim::Action>(a);
      }
    }
  } else {
    paths_.compute(obs.map, std::span(&target, 1), obs.self);
    step = paths_.first_step_from(obs.self);
  }
  if (!step) return grid::wander(obs.map, obs.self, heading_, rng_);
  heading_ = static_cast<int>(*step);
  return *step;
}

}  // namespace railsan::policy
