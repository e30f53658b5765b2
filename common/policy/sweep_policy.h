#pragma once
// The area-split coverage sweep: the classic coverage-path-planning baseline. The free area is cut
// into one vertical strip per robot and each robot sweeps its strip boustrophedon-style, over and
// over, ignoring the priority map entirely: it shows what covering the floor blindly achieves.
#include <cstddef>
#include <vector>

#include "grid/grid_paths.h"
#include "policy/policy.h"
#include "base/rng.h"

namespace railsan::policy {

// The columns [begin, end) of a vertical strip.
struct ColumnRange {
  int begin = 0;
  int end = 0;
  friend bool operator==(const ColumnRange&, const ColumnRange&) = default;
};

// Splits the map into `strips` column ranges (left to right, together covering every column) with
// nearly equal numbers of free cells: strip i ends at the column where the running count of free
// cells comes closest to (i+1)/strips of all of them (ties: the earlier column), and every strip is
// at least one column wide while the map has columns to spare. strips >= 1.
std::vector<ColumnRange> split_into_strips(const sim::StationMap& map, int strips);

// The boustrophedon waypoints of a strip: lanes are rows 2r+1 apart, centred on the map's height
// so that the footprints tile the rows; on each lane, the free cells from r columns inside the
// strip's left edge to r inside its right edge (so that the footprints tile the strip's columns
// and stay inside it; the middle column of a strip narrower than a footprint), left to right on
// one lane and right to left on the next lane that has any.
std::vector<sim::Cell> sweep_waypoints(const sim::StationMap& map, ColumnRange strip, int footprint_radius_cells);

// Robot i of a team of k (k = observation.team.size(), 1 when the team is not published) sweeps
// strip i of split_into_strips(map, k): it takes the first move of a shortest path to its next
// waypoint, which counts as reached once the robot stands on it; waypoints it cannot reach are
// dropped when the plan is made. After the last waypoint it starts again from the first
// (contamination spreads and crowds move). The strips and waypoints are computed once per episode
// and again when the map's size, the team's size, the robot's index or the footprint changes. A
// strip with no reachable waypoint (all obstacles, or cut off) falls back to sweeping the whole
// map; with nothing reachable at all the robot wanders.
class SweepPolicy final : public Policy {
 public:
  void reset(std::uint64_t seed) override;
  sim::Action act(const Observation& observation) override;
  std::string_view name() const override { return "sweep"; }

 private:
  struct PlanKey {
    int rows = -1;
    int cols = -1;
    int team_size = 0;
    int self_index = -1;
    int footprint_radius_cells = -1;
    friend bool operator==(const PlanKey&, const PlanKey&) = default;
  };
  void plan(const Observation& obs, const PlanKey& key);

  base::Rng rng_;
  int heading_ = -1;
  bool planned_ = false;
  PlanKey key_;
  grid::DistanceField reachable_;         // from where the robot stood when the plan was made
  std::vector<sim::Cell> waypoints_;  // reachable ones only, in sweep order
  std::size_t next_ = 0;            // the first waypoint not reached yet
  grid::DistanceField paths_;             // per-step scratch: steps to the next waypoint
};

}  // namespace railsan::policy
