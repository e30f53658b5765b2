// Grouping passengers into clusters (single linkage) and picking each person's current position.
#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <unordered_map>

#include <fmt/format.h>

#include "wifi/wifi.h"

namespace railsan::wifi {

namespace {

struct GridPoint {
  std::int64_t cx, cy;  // grid cell
  std::size_t index;    // into the positions
};

struct GridCell {
  std::int64_t cx, cy;
  std::size_t begin, end;  // its points, as a range of the sorted GridPoints
};

// Union-find with path halving; the grid cells are its elements.
class DisjointSets {
 public:
  explicit DisjointSets(std::size_t n) : parent_(n) {
    for (std::size_t i = 0; i < n; ++i) parent_[i] = i;
  }
  std::size_t find(std::size_t i) {
    while (parent_[i] != i) i = parent_[i] = parent_[parent_[i]];
    return i;
  }
  void unite(std::size_t a, std::size_t b) {
    a = find(a);
    b = find(b);
    if (a != b) parent_[std::max(a, b)] = std::min(a, b);
  }

 private:
  std::vector<std::size_t> parent_;
};

// The positions bucketed into square cells, sorted by (cx, cy); positions too far out for a cell
// index (NaN, inf or absurd) are left out.
struct Grid {
  std::vector<GridPoint> points;
  std::vector<GridCell> cells;

  std::optional<std::size_t> find_cell(std::int64_t cx, std::int64_t cy) const {
    const auto it = std::lower_bound(cells.begin(), cells.end(), std::pair{cx, cy}, [](const GridCell& c, const auto& key) {
      return c.cx != key.first ? c.cx < key.first : c.cy < key.second;
    });
    if (it == cells.end() || it->cx != cx || it->cy != cy) return std::nullopt;
    return static_cast<std::size_t>(it - cells.begin());
  }
};

Grid bucket(const std::vector<Position>& positions, double side) {
  // Beyond this a cell index would lose precision (and the "one cell, one group" rule with it).
  constexpr double kMaxCellIndex = 4.0e15;
  Grid grid;
  grid.points.reserve(positions.size());
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const double gx = std::floor(positions[i].x_m / side), gy = std::floor(positions[i].y_m / side);
    if (!(std::fabs(gx) < kMaxCellIndex && std::fabs(gy) < kMaxCellIndex)) continue;
    grid.points.push_back({static_cast<std::int64_t>(gx), static_cast<std::int64_t>(gy), i});
  }
  std::sort(grid.points.begin(), grid.points.end(), [](const GridPoint& a, const GridPoint& b) {
    return a.cx != b.cx ? a.cx < b.cx : a.cy != b.cy ? a.cy < b.cy : a.index < b.index;
  });
  for (std::size_t k = 0; k < grid.points.size(); ++k) {
    if (grid.cells.empty() || grid.cells.back().cx != grid.points[k].cx || grid.cells.back().cy != grid.points[k].cy) {
      grid.cells.push_back({grid.points[k].cx, grid.points[k].cy, k, k});
    }
    grid.cells.back().end = k + 1;
  }
  return grid;
}

// Single linkage over the cells: two cells are one group when some pair of their people is
// within link_m. Two people within link are at most kReach cells apart along each axis.
DisjointSets link_cells(const Grid& grid, const std::vector<Position>& positions, double link_m) {
  constexpr int kReach = 2;
  const double link_sq = link_m * link_m;
  auto linked = [&](const GridCell& a, const GridCell& b) {
    for (std::size_t i = a.begin; i < a.end; ++i) {
      const Position& p = positions[grid.points[i].index];
      for (std::size_t j = b.begin; j < b.end; ++j) {
        const Position& q = positions[grid.points[j].index];
        const double dx = p.x_m - q.x_m, dy = p.y_m - q.y_m;
        if (dx * dx + dy * dy <= link_sq) return true;
      }
    }
    return false;
  };
  DisjointSets groups(grid.cells.size());
  for (std::size_t a = 0; a < grid.cells.size(); ++a) {
    // Each pair of cells once: only the neighbours that come after this cell in (cx, cy) order.
    for (int dx = 0; dx <= kReach; ++dx) {
      for (int dy = -kReach; dy <= kReach; ++dy) {
        if (dx == 0 && dy <= 0) continue;
        const auto b = grid.find_cell(grid.cells[a].cx + dx, grid.cells[a].cy + dy);
        if (!b || groups.find(a) == groups.find(*b)) continue;  // already one group: no need to measure
        if (linked(grid.cells[a], grid.cells[*b])) groups.unite(a, *b);
      }
    }
  }
  return groups;
}

// Each group's centre, people and radius, sorted by (y, x, people, radius). Sums run in input
// order, so that the result does not depend on the grid's internal order.
std::vector<Cluster> describe_groups(const std::vector<Position>& positions, const Grid& grid, DisjointSets& groups) {
  const std::size_t none = grid.cells.size();
  std::vector<std::size_t> cell_of(positions.size(), none);
  for (std::size_t c = 0; c < grid.cells.size(); ++c)
    for (std::size_t k = grid.cells[c].begin; k < grid.cells[c].end; ++k) cell_of[grid.points[k].index] = c;
  struct Sums {
    double x = 0, y = 0, accuracy = 0;
    std::uint32_t people = 0;
  };
  std::unordered_map<std::size_t, std::size_t> cluster_of_root;
  std::vector<Sums> sums;
  std::vector<std::size_t> cluster_of(positions.size(), 0);
  for (std::size_t i = 0; i < positions.size(); ++i) {
    if (cell_of[i] == none) continue;
    const auto [it, added] = cluster_of_root.try_emplace(groups.find(cell_of[i]), sums.size());
    if (added) sums.emplace_back();
    cluster_of[i] = it->second;
    Sums& s = sums[it->second];
    s.x += positions[i].x_m;
    s.y += positions[i].y_m;
    s.accuracy += positions[i].accuracy_m;
    ++s.people;
  }
  std::vector<Cluster> clusters(sums.size());
  for (std::size_t c = 0; c < sums.size(); ++c) {
    clusters[c] = {sums[c].x / sums[c].people, sums[c].y / sums[c].people, 0.0, sums[c].people};
  }
  std::vector<double> farthest(sums.size(), 0.0);
  for (std::size_t i = 0; i < positions.size(); ++i) {
    if (cell_of[i] == none) continue;
    const Cluster& c = clusters[cluster_of[i]];
    farthest[cluster_of[i]] = std::max(farthest[cluster_of[i]], std::hypot(positions[i].x_m - c.x_m, positions[i].y_m - c.y_m));
  }
  // The positions are only known to within their accuracy, so the group may reach that much further.
  for (std::size_t c = 0; c < sums.size(); ++c) clusters[c].radius_m = farthest[c] + sums[c].accuracy / sums[c].people;
  std::sort(clusters.begin(), clusters.end(), [](const Cluster& a, const Cluster& b) {
    if (a.y_m != b.y_m) return a.y_m < b.y_m;
    if (a.x_m != b.x_m) return a.x_m < b.x_m;
    if (a.people != b.people) return a.people < b.people;
    return a.radius_m < b.radius_m;
  });
  return clusters;
}

}  // namespace

std::vector<Cluster> cluster_positions(const std::vector<Position>& positions, double link_m) {
  if (!std::isfinite(link_m) || !(link_m > 0.0)) {
    throw std::invalid_argument(fmt::format("cluster_positions: link_m {} must be a finite distance > 0 metres", link_m));
  }
  // Grid cells of side link/1.5: two people in one cell are at most 0.943 link apart (the diagonal),
  // so a cell's people are always one group and only pairs across cells need measuring.
  const Grid grid = bucket(positions, link_m / 1.5);
  if (grid.points.empty()) return {};
  DisjointSets groups = link_cells(grid, positions, link_m);
  return describe_groups(positions, grid, groups);
}

std::vector<Position> latest_per_person(const std::vector<Position>& positions, double window_s, double now_s) {
  std::unordered_map<std::string_view, std::size_t> latest;  // anon id -> index of its latest position
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const Position& p = positions[i];
    if (!(p.time_s > now_s - window_s && p.time_s <= now_s)) continue;
    const auto [it, added] = latest.try_emplace(p.anon_id, i);
    if (!added && p.time_s >= positions[it->second].time_s) it->second = i;
  }
  std::vector<Position> out;
  out.reserve(latest.size());
  for (const auto& [id, index] : latest) out.push_back(positions[index]);
  std::sort(out.begin(), out.end(), [](const Position& a, const Position& b) { return a.anon_id < b.anon_id; });
  return out;
}

}  // namespace railsan::wifi
