#pragma once
// One episode of the paper's world: the game that the server, the experiments and the tests drive.
// Pure and deterministic: the same map, config, team size and seed give the same episode, bit for
// bit. No I/O, no threads, no DDS.
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include <opencv2/core.hpp>

#include "sim/actions.h"
#include "sim/crowd.h"
#include "sim/rules.h"
#include "sim/sim_config.h"
#include "sim/station_map.h"

namespace railsan::sim {

struct RobotStep {
  Cell position;       // after the move
  bool moved = false;  // false when the move was blocked (obstacle or map edge) or the robot idled
  bool acted = true;   // false when the robot had no action this step: it stayed and did not clean
  double cp = 0.0;     // Eq. (1), after the overlap rule
  double reward = 0.0; // Eq. (2)
};

struct StepOutcome {
  int step = 0;  // steps taken so far, this one included
  std::vector<RobotStep> robots;
  Metrics metrics;
  bool done = false;
  bool reached_goal = false;
};

class Episode {
 public:
  // Random distinct free start cells (stream 1 of the seed: a smaller team starts on a prefix of a
  // larger team's cells, and the clusters do not depend on the team size).
  Episode(std::shared_ptr<const StationMap> map, const SimConfig& config, int robots, std::uint64_t seed);
  // Explicit start cells (each must be free).
  Episode(std::shared_ptr<const StationMap> map, const SimConfig& config, std::vector<Cell> starts,
          std::uint64_t seed);

  // Applies one action per robot: all moves at once, then cleaning in ascending robot id (a cell
  // covered by several footprints is counted once, for the lowest id), then the crowd update and,
  // every psi steps, spreading. Throws std::invalid_argument on a wrong number of actions and
  // std::logic_error once the episode is over.
  StepOutcome step(std::span<const Action> actions);
  // The same, where a robot without an action (nullopt: its agent was silent or is gone) stays put
  // and does not clean: cp 0, reward 0, acted false.
  StepOutcome step(std::span<const std::optional<Action>> actions);

  // Replaces the heatmap (a persisted state, a hand-made test grid). It must have the map's size,
  // hold values in [0, 1] and 0 on obstacles; throws std::invalid_argument otherwise.
  void restore_priority(const cv::Mat1f& priority);

  const StationMap& map() const { return *map_; }
  const SimConfig& config() const { return config_; }
  const cv::Mat1f& priority() const { return priority_; }
  // 0 where no robot has cleaned yet; k+1 where robot k cleaned last (for pictures).
  const cv::Mat1b& wake() const { return wake_; }
  const std::vector<Cell>& robots() const { return robots_; }
  int robot_count() const { return static_cast<int>(robots_.size()); }
  cv::Rect footprint_of(int robot) const;
  const Crowd& crowd() const { return crowd_; }
  int steps_taken() const { return step_; }
  const Metrics& metrics() const { return metrics_; }
  bool done() const { return done_; }
  bool reached_goal() const { return reached_goal_; }
  std::uint64_t seed() const { return seed_; }

 private:
  void finish_step_bookkeeping();
  void mark_wake(const cv::Rect& footprint, unsigned char robot_tag);

  std::shared_ptr<const StationMap> map_;
  SimConfig config_;
  std::uint64_t seed_;
  cv::Mat1f kernel_;
  Crowd crowd_;
  cv::Mat1f priority_;
  cv::Mat1b wake_;
  std::vector<Cell> robots_;
  std::size_t free_cells_ = 0;
  int step_ = 0;
  Metrics metrics_;
  bool done_ = false;
  bool reached_goal_ = false;
};

// Distinct random free cells for a team, drawn from `rng` (throws if the map has too few).
std::vector<Cell> random_start_cells(const StationMap& map, int robots, Rng& rng);

}  // namespace railsan::sim
