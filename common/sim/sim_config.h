#pragma once
// Every constant of the simulated world, in one validated place. Defaults follow the paper where it
// gives a figure and are calibrated (docs/simulation.md) where it does not.
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace railsan::sim {

struct ClusterConfig {
  double probability = 0.02;  // paper: each free cell starts a cluster with p = 0.02
  int count = 0;              // > 0: exactly this many clusters instead (case study 2: 100..700)
  double peak = 1.0;          // priority at a cluster's centre (the maximum priority is 1)
  double sigma_cells = 1.25;  // Gaussian profile of a cluster's deposit (calibrated)
  double radius_cells = 5.0;  // deposit cut-off: the paper's 5 m "area interested by the infection"
};

struct SpreadingConfig {
  double sigma_cells = 0.9;  // paper: N(0, sigma^2), sigma = 0.9
  int period_steps = 2;      // psi: one convolution every psi steps (calibrated)
};

struct CleaningConfig {
  int footprint_radius_cells = 1;  // square footprint of side 2r+1 around the robot
  double penalty = -2.0;           // Eq. (2): reward when nothing was cleaned
  double clean_threshold = 0.05;   // a free cell is clean when its priority <= this (calibrated)
};

struct EpisodeConfig {
  double goal_clean_fraction = 0.98;  // paper: the episode ends when 98% of the map is clean...
  int max_steps = 400;                // ...or after 400 steps
};

struct CrowdConfig {
  bool moving = false;              // case study 2: clusters move and are re-observed
  int update_period_steps = 15;     // paper: the simulated WiFi updates clusters every 15 steps
  double max_reduction = 0.3;       // paper: cluster counts randomly reduced by up to 30%
  double speed_cells_per_step = 0.5;  // probability that a cluster moves one cell in a step
  double turn_probability = 0.1;      // probability that a moving cluster picks a new heading
  // What a group of people deposits when it is observed (the moving crowd's updates and the WiFi
  // crowd's clusters). 0 keeps the saturating profile of `clusters.*` at every update; > 0 adds
  // people * deposit_per_person * exp(-d^2 / 2 sigma^2) onto what the cell holds, capped at 1.
  double deposit_per_person = 0.005;  // calibrated: docs/simulation.md, case study 2
  double sigma_cells = 1.0;         // Gaussian profile of a moving group's deposit (calibrated)
  double radius_cells = 3.0;        // cut-off of a moving group's deposit (calibrated)
  int max_people = 10;              // a simulated moving cluster holds 1..max_people people
  // With deposit_per_person > 0 a moving crowd starts from the dirt the day has left so far: each
  // free cell starts a static clusters.* cluster with this probability (the WiFi crowd keeps the
  // config's clusters.* for the same reason). Without it the station is 98% clean at step 0.
  double start_probability = 0.02;
};

struct SimConfig {
  ClusterConfig clusters;
  SpreadingConfig spreading;
  CleaningConfig cleaning;
  EpisodeConfig episode;
  CrowdConfig crowd;
};

// One row of the configuration schema: the YAML key, where the value lives, its allowed closed
// range and what it means. Parsing, validation, `railsan config` and the docs all use this table.
struct ConfigField {
  std::string_view key;  // "section.name"
  std::variant<double*, int*, bool*> value;
  double min;
  double max;
  std::string_view doc;
};

std::vector<ConfigField> config_fields(SimConfig& config);

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Every out-of-range field, one message each ("spreading.sigma_cells = -1 is outside [0.1, 10]").
std::vector<std::string> config_errors(const SimConfig& config);

// Throws ConfigError listing all problems.
void require_valid(const SimConfig& config);

}  // namespace railsan::sim
