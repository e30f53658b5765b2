#include "grid/grid_paths.h"

#include <array>

#include "sim/rules.h"

namespace railsan::grid {

void DistanceField::compute(const sim::StationMap& map, std::span<const sim::Cell> sources,
                            std::optional<sim::Cell> until) {
  rows_ = map.rows();
  cols_ = map.cols();
  // The counts live on the map plus a one-cell border of kBlocked, with obstacles kBlocked too, so
  // the search tests each neighbour once, with no bounds or obstacle look-ups (several searches run
  // every step of every robot).
  stride_ = cols_ + 2;
  const auto cells = static_cast<std::size_t>(rows_ + 2) * static_cast<std::size_t>(stride_);
  steps_.assign(cells, kBlocked);
  for (int r = 0; r < rows_; ++r) {
    const unsigned char* free = map.free.ptr(r);
    int* out = &steps_[padded_index({r, 0})];
    for (int c = 0; c < cols_; ++c) out[c] = free[c] != 0 ? kUnreachable : kBlocked;
  }
  std::array<int, sim::kActionCount> neighbour{};
  for (int a = 0; a < sim::kActionCount; ++a)
    neighbour[a] = sim::kActionOffsets[a].drow * stride_ + sim::kActionOffsets[a].dcol;

  queue_.resize(cells);
  std::size_t tail = 0;
  for (const sim::Cell& s : sources) {
    if (!map.in_bounds(s)) continue;
    const int index = padded_index(s);
    if (steps_[index] == kUnreachable) {  // free, and not listed twice
      steps_[index] = 0;
      queue_[tail++] = index;
    }
  }
  // Once `until` has its count, every cell nearer than it has one too: stop there.
  const int stop = until && map.in_bounds(*until) ? padded_index(*until) : -1;
  for (std::size_t head = 0; head < tail && (stop < 0 || steps_[stop] < 0); ++head) {
    const int index = queue_[head];
    const int next_steps = steps_[index] + 1;
    for (const int offset : neighbour) {
      const int to = index + offset;
      if (steps_[to] != kUnreachable) continue;  // reached already, an obstacle or the border
      steps_[to] = next_steps;
      queue_[tail++] = to;
    }
  }
}

int DistanceField::steps_to(sim::Cell cell) const {
  if (cell.row < 0 || cell.col < 0 || cell.row >= rows_ || cell.col >= cols_) return kUnreachable;
  const int steps = steps_[padded_index(cell)];
  return steps < 0 ? kUnreachable : steps;
}

std::optional<sim::Action> DistanceField::first_step_from(sim::Cell from) const {
  if (steps_to(from) == 0) return std::nullopt;
  // Straight moves (the even actions) are tried before diagonal ones, so that where a straight and
  // a diagonal move are equally short the path runs along the row or column instead of zig-zagging
  // (a sweep's lane changes stay on the column where they were drawn).
  static constexpr std::array<int, sim::kActionCount> kStraightFirst{0, 2, 4, 6, 1, 3, 5, 7};
  std::optional<sim::Action> best;
  int best_steps = kUnreachable;
  for (const int a : kStraightFirst) {
    const sim::Offset o = sim::kActionOffsets[a];
    // Only free cells are ever reached, so a neighbour with a count is a move that is allowed.
    const int steps = steps_to({from.row + o.drow, from.col + o.dcol});
    if (steps == kUnreachable) continue;
    if (best_steps == kUnreachable || steps < best_steps) {  // strict: ties keep the earlier move
      best_steps = steps;
      best = static_cast<sim::Action>(a);
    }
  }
  return best;
}

sim::Action wander(const sim::StationMap& map, sim::Cell from, int& heading, base::Rng& rng) {
  if (heading >= 0 && !(sim::apply_move(map, from, static_cast<sim::Action>(heading)) == from))
    return static_cast<sim::Action>(heading);
  std::array<int, sim::kActionCount> moving{};
  int n = 0;
  for (int a = 0; a < sim::kActionCount; ++a)
    if (!(sim::apply_move(map, from, static_cast<sim::Action>(a)) == from)) moving[n++] = a;
  // Walled in on all sides: any action is as good (none moves).
  heading = n == 0 ? static_cast<int>(rng.below(sim::kActionCount))
                   : moving[rng.below(static_cast<std::uint64_t>(n))];
  return static_cast<sim::Action>(heading);
}

}  // namespace railsan::grid
