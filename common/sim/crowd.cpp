#include "sim/crowd.h"

#include <algorithm>
#include <stdexcept>

#include <fmt/format.h>

#include "sim/actions.h"
#include "sim/rules.h"

namespace railsan::sim {

Crowd::Crowd(const StationMap& map, const SimConfig& config, std::uint64_t seed)
    : config_(config.crowd),
      stamp_(cluster_stamp(config.clusters.peak, config.clusters.sigma_cells, config.clusters.radius_cells)),
      group_stamp_(cluster_stamp(1.0, config.crowd.sigma_cells, config.crowd.radius_cells)),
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
  // Drawn after every cell, heading and rank, so that those are the same whatever the deposit model;
  // static crowds and the saturating model draw nothing here (case study 1 is unchanged by it).
  if (config_.moving && config_.deposit_per_person > 0.0) {
    const auto most = static_cast<std::uint64_t>(config_.max_people);
    for (Cluster& k : clusters_) k.people = 1 + static_cast<int>(rng_.below(most));
    for (int r = 0; r < map.rows(); ++r)
      for (int c = 0; c < map.cols(); ++c)
        if (map.free(r, c) && rng_.bernoulli(config_.start_probability)) start_dirt_.push_back({r, c});
  }
}

void Crowd::deposit_start(cv::Mat1f& priority, const StationMap& map) const {
  for (const Cell& c : start_dirt_) deposit(priority, map, stamp_, c);
  deposit_onto(priority, map);
}

std::size_t Crowd::present() const {
  std::size_t n = 0;
  for (const Cluster& k : clusters_) n += k.rank < 1.0 - reduction_;
  return n;
}

CrowdState Crowd::state() const { return {rng_.state(), clusters_, reduction_}; }

void Crowd::deposit_group(cv::Mat1f& priority, const StationMap& map, std::uint64_t people, Cell centre) const {
  // Above 1 / deposit_per_person people a group saturates its centre anyway.
  const double share = std::min(1.0, static_cast<double>(people) * config_.deposit_per_person);
  deposit_adding(priority, map, group_stamp_, share, centre);
}

void Crowd::restore(const CrowdState& state, const StationMap& map) {
  if (state.rng == std::array<std::uint64_t, 4>{}) {
    throw std::invalid_argument("the crowd's random state is all zero (xoshiro256** would draw only zeros)");
  }
  if (!(state.reduction >= 0.0 && state.reduction <= 1.0)) {
    throw std::invalid_argument(fmt::format("the crowd's reduction {} is outside [0, 1]", state.reduction));
  }
  for (std::size_t i = 0; i < state.clusters.size(); ++i) {
    const Cluster& k = state.clusters[i];
    if (!map.is_free(k.cell)) {
      throw std::invalid_argument(fmt::format("cluster {} is at ({}, {}), which is not a free cell of the {} x {} map", i,
                                              k.cell.row, k.cell.col, map.rows(), map.cols()));
    }
    if (k.heading < 0 || k.heading >= kActionCount) {
      throw std::invalid_argument(
          fmt::format("cluster {} has heading {}, outside 0..{}", i, k.heading, kActionCount - 1));
    }
    if (!(k.rank >= 0.0 && k.rank < 1.0)) {
      throw std::invalid_argument(fmt::format("cluster {} has rank {}, outside [0, 1)", i, k.rank));
    }
    if (k.people < 1 || k.people > config_.max_people) {
      throw std::invalid_argument(
          fmt::format("cluster {} holds {} people, outside 1..{} (crowd.max_people)", i, k.people, config_.max_people));
    }
  }
  rng_.set_state(state.rng);
  clusters_ = state.clusters;
  reduction_ = state.reduction;
}

void Crowd::deposit_onto(cv::Mat1f& priority, const StationMap& map) const {
  const bool groups = config_.moving && config_.deposit_per_person > 0.0;
  for (const Cluster& k : clusters_) {
    if (!(k.rank < 1.0 - reduction_)) continue;
    if (groups) {
      deposit_group(priority, map, static_cast<std::uint64_t>(k.people), k.cell);
    } else {
      deposit(priority, map, stamp_, k.cell);
    }
  }
}

void Crowd::deposit_at(cv::Mat1f& priority, const StationMap& map, std::span<const ObservedGroup> groups) const {
  for (const ObservedGroup& g : groups) {
    if (config_.deposit_per_person > 0.0) {
      deposit_group(priority, map, g.people, g.cell);
    } else {
      deposit(priority, map, stamp_, g.cell);
    }
  }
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
