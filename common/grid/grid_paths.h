#pragma once
// Shortest paths on the station grid, shared by the path-following policies (planner, sweep) and
// the simulated crowd of railsan-wifi (tools/wifi/crowd_sim).
// Moves are exactly sim::apply_move's: one cell in any of the 8 directions, allowed when the
// destination is free (so a diagonal may pass between two obstacles that touch at a corner), each
// costing one step. Between free cells that makes every path reversible, so the steps from a
// target to a robot are also the steps from the robot to the target.
#include <optional>
#include <span>
#include <vector>

#include "base/rng.h"
#include "sim/actions.h"
#include "sim/station_map.h"

namespace railsan::grid {

inline constexpr int kUnreachable = -1;

// Steps from the nearest of a set of source cells to every cell, by breadth-first search.
// Reusable: compute() keeps its buffers, so a policy can run it every step without allocating.
class DistanceField {
 public:
  // Sources off the map or on obstacles are ignored (no robot stands there); obstacle cells are
  // never entered. With `until`, the search stops as soon as that cell is reached: every cell
  // nearer than it has its count by then, so first_step_from(until) is the same as after a full
  // search (the planners ask just that), while cells as far or further may read as unreachable.
  void compute(const sim::StationMap& map, std::span<const sim::Cell> sources,
               std::optional<sim::Cell> until = std::nullopt);

  // kUnreachable for obstacles, cells no source reaches and cells off the map.
  int steps_to(sim::Cell cell) const;
  bool reaches(sim::Cell cell) const { return steps_to(cell) != kUnreachable; }

  // The first move of a shortest path from `from` to the nearest source: the move to the free
  // neighbour with the fewest steps left; ties go to straight moves before diagonal ones, then to
  // action order (N, E, S, W, then NE, SE, SW, NW). Nothing when `from` is a source or no
  // neighbour is reached.
  std::optional<sim::Action> first_step_from(sim::Cell from) const;

 private:
  static constexpr int kBlocked = -2;  // obstacles and the border, never entered
  int padded_index(sim::Cell c) const { return (c.row + 1) * stride_ + c.col + 1; }

  int rows_ = 0;
  int cols_ = 0;
  int stride_ = 0;          // cols_ + 2
  std::vector<int> steps_;  // row-major over the map framed by a border of kBlocked
  std::vector<int> queue_;  // BFS frontier, as indices into steps_
};

// The fallback move when a path-following policy has nowhere to go (like greedy on clean floor):
// keep `heading` while it moves the robot, otherwise turn to a random move that does. `heading` is
// the policy's state, -1 before its first move.
sim::Action wander(const sim::StationMap& map, sim::Cell from, int& heading, base::Rng& rng);

}  // namespace railsan::grid
