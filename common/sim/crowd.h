#pragma once
// Where contamination comes from: clusters of people. Static clusters (case study 1) deposit once
// at the start of an episode; moving clusters (case study 2) walk around and are re-observed by a
// simulated WiFi update every update_period_steps, when a random share of up to max_reduction of
// them is absent (passengers leaving and arriving). What an observed group deposits is
// `crowd.deposit_per_person` per person, added onto the floor (docs/simulation.md, case study 2).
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
  int people = 1;       // 1..crowd.max_people: a bigger group deposits more
  friend bool operator==(const Cluster&, const Cluster&) = default;
};

// A group seen by WiFi (railsan-wifi's clusters): where its centre falls and how many people it holds.
struct ObservedGroup {
  Cell cell;
  std::uint64_t people = 1;
  friend bool operator==(const ObservedGroup&, const ObservedGroup&) = default;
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

  // The deposit at step 0: the present clusters, and a moving group crowd's starting dirt.
  void deposit_start(cv::Mat1f& priority, const StationMap& map) const;
  // Deposits the present clusters onto the priority map: static clusters (and moving ones with
  // crowd.deposit_per_person = 0) the saturating clusters.* profile, moving ones the group deposit.
  void deposit_onto(cv::Mat1f& priority, const StationMap& map) const;
  // Deposits each observed group (railsan-wifi) as a moving cluster of that many people is
  // deposited; with crowd.deposit_per_person = 0, one clusters.* profile per group.
  void deposit_at(cv::Mat1f& priority, const StationMap& map, std::span<const ObservedGroup> groups) const;

  // Advances one step. Returns true when this step is a WiFi update (moving crowds only): the
  // present set has been redrawn and the caller should deposit again.
  bool advance(const StationMap& map, int step);

  const std::vector<Cluster>& clusters() const { return clusters_; }
  double reduction() const { return reduction_; }
  std::size_t present() const;

  CrowdState state() const;
  // Continues from a saved state: the crowd then advances exactly as the one that saved it. Throws
  // std::invalid_argument naming the cluster and the value when a cluster is off the map's free
  // cells, its heading is not an action index, its rank is outside [0, 1) or its people outside
  // 1..crowd.max_people, when the reduction is
  // outside [0, 1] or the random state is all zero; the crowd is left untouched then.
  void restore(const CrowdState& state, const StationMap& map);

 private:
  // Adds one group of `people` at `centre` (crowd.deposit_per_person > 0).
  void deposit_group(cv::Mat1f& priority, const StationMap& map, std::uint64_t people, Cell centre) const;

  CrowdConfig config_;
  cv::Mat1f stamp_;        // clusters.*: the starting dirt, and every update's with deposit_per_person = 0
  cv::Mat1f group_stamp_;  // crowd.sigma_cells / radius_cells, peak 1: one person's share, scaled
  base::Rng rng_;
  std::vector<Cluster> clusters_;
  std::vector<Cell> start_dirt_;  // crowd.start_probability's clusters; only deposited at step 0
  double reduction_ = 0.0;  // share of clusters absent since the last update
};

}  // namespace railsan::sim
