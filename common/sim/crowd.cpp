#include "sim/crowd.h"

#include "sim/actions.h"
#include "sim/rules.h"

namespace railsan::sim {

Crowd::Crowd(const StationMap& map, const SimConfig& config, std::uint64_t seed)
    : config_(config.crowd),
      stamp_(cluster_stamp(config.clusters.peak, config.clusters.sigma_cells, config.clusters.radius_cells)),
      rng_(seed) {
  auto add = [&](Cell c) {
    Cluster k;
    k.cell = c;
    k.heading = static_cast<int>(rng_.below(kActionCount));
    k.rank = rng_.uniform01();
    clusters_.push_back(k);
  };
  if (config.clusters.count > 0) {
    // Uniform over free cells (with replacement: two groups may stand on one cell).
    std::vector<Cell> free_cells;
    free_cells.reserve(map.free_cells());
    for (int r = 0; r < map.rows(); ++r)
      for (int c = 0; c < map.cols(); ++c)
        if (map.free(r, c)) free_cells.push_back({r, c});
    for (int i = 0; i < config.clusters.count; ++i) add(free_cells[rng_.below(free_cells.size())]);
  } else {
    for (int r = 0; r < map.rows(); ++r)
      for (int c = 0; c < map.cols(); ++c)
        if (map.free(r, c) && rng_.bernoulli(config.clusters.probability)) add({r, c});
  }
}

std::size_t Crowd::present() const {
  std::size_t n = 0;
  for (const Cluster& k : clusters_) n += k.rank < 1.0 - reduction_;
  return n;
}

void Crowd::deposit_onto(cv::Mat1f& priority, const StationMap& map) const {
  for (const Cluster& k : clusters_) {
    if (k.rank < 1.0 - reduction_) deposit(priority, map, stamp_, k.cell);
  }
}

void Crowd::deposit_at(cv::Mat1f& priority, const StationMap& map, std::span<const Cell> centres) const {
  for (const Cell& c : centres) deposit(priority, map, stamp_, c);
}

bool Crowd::advance(const StationMap& map, int step) {
  if (!config_.moving) return false;
  for (Cluster& k : clusters_) {
    if (rng_.bernoulli(config_.turn_probability)) k.heading = static_cast<int>(rng_.below(kActionCount));
    if (!rng_.bernoulli(config_.speed_cells_per_step)) continue;
    const Cell next = apply_move(map, k.cell, static_cast<Action>(k.heading));
    if (next == k.cell) {
      k.heading = static_cast<int>(rng_.below(kActionCount));  // blocked: turn away
    } else {
      k.cell = next;
    }
  }
  if (step % config_.update_period_steps != 0) return false;
  reduction_ = rng_.uniform01() * config_.max_reduction;
  return true;
}

}  // namespace railsan::sim
