#pragma once
// Where contamination comes from: clusters of people. Static clusters (case study 1) deposit once
// at the start of an episode; moving clusters (case study 2) walk around and are re-observed by a
// simulated WiFi update every update_period_steps, when a random share of up to max_reduction of
// them is absent (passengers leaving and arriving).
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include <opencv2/core.hpp>

#include "base/rng.h"
#include "sim/sim_config.h"
#include "sim/station_map.h"

namespace railsan::sim {

struct Cluster {
  Cell cell;
  int heading = 0;      // index into kActionOffsets
  double rank = 0.0;    // in [0,1): present at an update when rank < 1 - reduction
  friend bool operator==(const Cluster&, const Cluster&) = default;
};

// Everything of a crowd that changes during an episode (a persisted server state): the rest follows
// from the config.
struct CrowdState {
  std::array<std::uint64_t, 4> rng{};  // the crowd's xoshiro256** words
  std::vector<Cluster> clusters;
  double reduction = 0.0;
  friend bool operator==(const CrowdState&, const CrowdState&) = default;
};

class Crowd {
 public:
  Crowd(const StationMap& map, const SimConfig& config, std::uint64_t seed);

  // Deposits the present clusters onto the priority map.
  void deposit_onto(cv::Mat1f& priority, const StationMap& map) const;
  // Deposits one cluster's profile at each of `centres` (observed clusters: railsan-wifi).
  void deposit_at(cv::Mat1f& priority, const StationMap& map, std::span<const Cell> centres) const;

  // Advances one step. Returns true when this step is a WiFi update (moving crowds only): the
  // present set has been redrawn and the caller should deposit again.
  bool advance(const StationMap& map, int step);

  const std::vector<Cluster>& clusters() const { return clusters_; }
  double reduction() const { return reduction_; }
  std::size_t present() const;

  CrowdState state() const;
  // Continues from a saved state: the crowd then advances exactly as the one that saved it. Throws
  // std::invalid_argument naming the cluster and the value when a cluster is off the map's free
  // cells, its heading is not an action index or its rank is outside [0, 1), when the reduction is
  // outside [0, 1] or the random state is all zero; the crowd is left untouched then.
  void restore(const CrowdState& state, const StationMap& map);

 private:
  CrowdConfig config_;
  cv::Mat1f stamp_;
  base::Rng rng_;
  std::vector<Cluster> clusters_;
  double reduction_ = 0.0;  // share of clusters absent since the last update
};

}  // namespace railsan::sim
