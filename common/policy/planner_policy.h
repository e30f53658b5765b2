#pragma once
// The priority planner: a coordinating baseline that shares the contamination out by regions
// without any messages. Every step, every robot computes the same assignment from the same
// observation (the priority map and the team's cells), so the claims agree across the team.
#include <vector>

#include <opencv2/core.hpp>

#include "grid/grid_paths.h"
#include "policy/policy.h"
#include "base/rng.h"

namespace railsan::policy {

// Regions are square blocks tiling the map from the top-left corner (the last row and column of
// blocks may be cut by the map's edge). A block's value is the priority on its free cells; its
// target is the free cell whose footprint would clean the most (ties: the dirtier cell, then the
// first in row-major order). In ascending robot index, each robot claims the unclaimed block with
// value > 0 that maximises value / (1 + steps from the robot to the target); ties go to the first
// block in row-major order, and blocks whose target the robot cannot reach are skipped. When every
// block with priority is claimed already, the robot joins the best one anyway (helping beats
// idling). Then this robot takes the first move of a shortest path to its block's target, or, when
// it stands on it, the neighbouring move whose footprint holds the most. With no priority in reach
// it wanders: keeps its heading, turns at random when blocked. Re-plans every step.
class PlannerPolicy final : public Policy {
 public:
  // A block is kBlockFootprints footprints wide (9 x 9 cells for radius 1): big enough that a
  // robot's claim is worth a detour and the claims spread the team out, small enough that a
  // block is cleaned in a few passes (the default station has 12 x 20 blocks for up to 8 robots).
  static constexpr int kBlockFootprints = 3;
  static constexpr int block_side_cells(int footprint_radius_cells) {
    return kBlockFootprints * (2 * footprint_radius_cells + 1);
  }

  void reset(std::uint64_t seed) override;
  sim::Action act(const Observation& observation) override;
  std::string_view name() const override { return "planner"; }

 private:
  struct Region {
    double value = 0.0;          // priority on the block's free cells
    sim::Cell target;            // where a robot cleans the most of it...
    double target_clean = -1.0;  // ...this much (Eq. (1)); -1 before a free cell is seen
  };
  // Fills regions_ with the blocks that hold priority, in row-major block order.
  void survey_regions(const Observation& obs);
  // The best region for a robot whose distances are in paths_, or -1; claimed ones are skipped
  // when skip_claimed.
  int best_region(bool skip_claimed) const;

  base::Rng rng_;
  int heading_ = -1;
  // Per-step scratch, kept to avoid allocations.
  cv::Mat1d footprint_priority_;  // Eq. (1) for a footprint centred on each cell
  std::vector<Region> blocks_;    // every block, row-major
  std::vector<Region> regions_;   // the blocks with priority
  std::vector<int> block_of_col_;
  std::vector<bool> claimed_;
  std::vector<sim::Cell> team_;
  grid::DistanceField paths_;
};

}  // namespace railsan::policy
