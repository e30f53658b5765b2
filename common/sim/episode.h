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

// A robot's body (heterogeneous teams, the authors' follow-up work): how much it cleans and how far
// it goes in a step. The paper's robots all have the config's footprint and speed 1.
struct RobotBody {
  int footprint_radius_cells = 1;  // square footprint of side 2r+1
  int speed_cells = 1;             // cells moved per step in the action's direction
  friend bool operator==(const RobotBody&, const RobotBody&) = default;
};
inline constexpr int kMaxFootprintRadius = 10;
inline constexpr int kMaxSpeedCells = 5;
// Whether a body is within footprint 0..kMaxFootprintRadius, speed 1..kMaxSpeedCells: the one rule
// the simulation, the server (hellos) and the agents (episode starts) all apply.
constexpr bool valid_body(const RobotBody& b) {
  return b.footprint_radius_cells >= 0 && b.footprint_radius_cells <= kMaxFootprintRadius && b.speed_cells >= 1 &&
         b.speed_cells <= kMaxSpeedCells;
}
// Throws std::invalid_argument naming the robot and the value when a body is not valid_body.
void validate_body(const RobotBody& body, int robot);

struct RobotStep {
  Cell position;       // after the move
  bool moved = false;  // false when the move was blocked (obstacle or map edge) or the robot idled
  bool acted = true;   // false when the robot had no action this step: it stayed and did not clean
  double cp = 0.0;     // Eq. (1), after the overlap rule
  double reward = 0.0; // Eq. (2)
  cv::Rect cleaned;    // bounding box of the footprints swept this step (empty when idle)
};

struct StepOutcome {
  int step = 0;  // steps taken so far, this one included
  std::vector<RobotStep> robots;
  Metrics metrics;
  bool done = false;
  bool reached_goal = false;
};

// Everything of an episode that changes as it is played (a persisted server state: railsan-server
// --resume). The rest follows from the map and the config: the spreading kernel, the free-cell
// count, the metrics.
struct EpisodeSnapshot {
  std::uint64_t seed = 0;
  int step = 0;  // steps taken
  std::vector<Cell> robots;
  std::vector<RobotBody> bodies;
  cv::Mat1f priority;
  cv::Mat1b wake;
  CrowdState crowd;
  bool done = false;  // restore recomputes both from the heatmap and the step and checks them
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
  // Heterogeneous teams: one body per robot (random starts as above, or explicit ones). An empty
  // `bodies` means the paper's robots: the config's footprint, speed 1.
  Episode(std::shared_ptr<const StationMap> map, const SimConfig& config, std::vector<RobotBody> bodies,
          std::uint64_t seed);
  Episode(std::shared_ptr<const StationMap> map, const SimConfig& config, std::vector<Cell> starts,
          std::vector<RobotBody> bodies, std::uint64_t seed);

  // Applies one action per robot: all moves at once, then cleaning in ascending robot id (a cell
  // covered by several footprints is counted once, for the lowest id), then the crowd update and,
  // every psi steps, spreading. A robot of speed s moves up to s cells in its action's direction,
  // stopping at the first blocked one, and cleans its footprint at every cell it enters (where it
  // stands when the first move is blocked); cp is all it cleaned. Throws std::invalid_argument on a wrong number of actions and
  // std::logic_error once the episode is over.
  StepOutcome step(std::span<const Action> actions);
  // The same, where a robot without an action (nullopt: its agent was silent or is gone) stays put
  // and does not clean: cp 0, reward 0, acted false.
  StepOutcome step(std::span<const std::optional<Action>> actions);

  // Observed clusters (railsan-wifi): deposits each group whose centre is a free cell as the crowd
  // deposits a group of that many people (Crowd::deposit_at; centres off the map or on obstacles
  // are skipped) and updates the metrics. Returns how many were deposited.
  std::size_t deposit_observed(std::span<const ObservedGroup> groups);

  // A deep copy of what changes as the episode is played.
  EpisodeSnapshot snapshot() const;
  // The episode a snapshot was taken of, on the same map and config: it steps exactly, bit for bit,
  // as the original would have. Throws std::invalid_argument naming what does not fit the map or
  // the config: robots against bodies, a robot off the free cells, a body, the heatmap (as
  // restore_priority), the wake (the map's size, 0 on obstacles, at most the robot count), the step
  // (0..episode.max_steps), the crowd (Crowd::restore), or done / reached_goal disagreeing with
  // the ones recomputed from the heatmap and the step (a snapshot made under another config).
  static Episode restore(std::shared_ptr<const StationMap> map, const SimConfig& config,
                         const EpisodeSnapshot& snapshot);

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
  const std::vector<RobotBody>& bodies() const { return bodies_; }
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
  std::vector<RobotBody> bodies_;
  std::vector<std::vector<Cell>> paths_;  // per robot, the cells entered this step (scratch)
  std::size_t free_cells_ = 0;
  int step_ = 0;
  Metrics metrics_;
  bool done_ = false;
  bool reached_goal_ = false;
};

// Distinct random free cells for a team, drawn from `rng` (throws if the map has too few).
std::vector<Cell> random_start_cells(const StationMap& map, int robots, base::Rng& rng);

}  // namespace railsan::sim
