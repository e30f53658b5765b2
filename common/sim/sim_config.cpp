#include "sim/sim_config.h"

#include <fmt/format.h>

namespace railsan::sim {

std::vector<ConfigField> config_fields(SimConfig& c) {
  return {
      {"clusters.probability", &c.clusters.probability, 0.0, 1.0,
       "probability that a free cell starts a cluster at episode start (used when clusters.count is 0)"},
      {"clusters.count", &c.clusters.count, 0, 1'000'000,
       "exact number of clusters per episode; 0 means draw them with clusters.probability"},
      {"clusters.peak", &c.clusters.peak, 0.0, 1.0, "priority deposited at a cluster's centre"},
      {"clusters.sigma_cells", &c.clusters.sigma_cells, 0.1, 50.0,
       "standard deviation of a cluster's Gaussian deposit, in cells"},
      {"clusters.radius_cells", &c.clusters.radius_cells, 0.0, 100.0,
       "cut-off radius of a cluster's deposit, in cells"},
      {"spreading.sigma_cells", &c.spreading.sigma_cells, 0.1, 10.0,
       "standard deviation of the spreading Gaussian N(0, sigma^2), in cells"},
      {"spreading.period_steps", &c.spreading.period_steps, 0, 1'000'000,
       "psi: one spreading convolution every this many steps; 0 disables spreading"},
      {"cleaning.footprint_radius_cells", &c.cleaning.footprint_radius_cells, 0, 50,
       "a robot cleans the square of side 2r+1 centred on it"},
      {"cleaning.penalty", &c.cleaning.penalty, -1000.0, 0.0,
       "Eq. (2): reward when the cleaned footprint held no priority"},
      {"cleaning.clean_threshold", &c.cleaning.clean_threshold, 0.0, 1.0,
       "a free cell counts as clean when its priority is at most this"},
      {"episode.goal_clean_fraction", &c.episode.goal_clean_fraction, 0.0, 1.0,
       "the episode ends once this fraction of the free cells is clean"},
      {"episode.max_steps", &c.episode.max_steps, 1, 1'000'000, "the episode ends after this many steps"},
      {"crowd.moving", &c.crowd.moving, 0, 1,
       "case study 2: clusters move and are re-deposited at every WiFi update"},
      {"crowd.update_period_steps", &c.crowd.update_period_steps, 1, 1'000'000,
       "steps between two WiFi updates of the cluster positions"},
      {"crowd.max_reduction", &c.crowd.max_reduction, 0.0, 1.0,
       "at each update, up to this fraction of the clusters is absent (departures)"},
      {"crowd.speed_cells_per_step", &c.crowd.speed_cells_per_step, 0.0, 1.0,
       "probability that a cluster moves one cell in a step"},
      {"crowd.turn_probability", &c.crowd.turn_probability, 0.0, 1.0,
       "probability that a cluster picks a new random heading in a step"},
      {"crowd.deposit_per_person", &c.crowd.deposit_per_person, 0.0, 1.0,
       "priority an observed group adds at its centre per person (moving and WiFi crowds); 0 = deposit the "
       "clusters.* profile, saturating, at every update"},
      {"crowd.sigma_cells", &c.crowd.sigma_cells, 0.1, 50.0,
       "standard deviation of an observed group's Gaussian deposit, in cells (with crowd.deposit_per_person > 0)"},
      {"crowd.radius_cells", &c.crowd.radius_cells, 0.0, 100.0,
       "cut-off radius of an observed group's deposit, in cells (with crowd.deposit_per_person > 0)"},
      {"crowd.max_people", &c.crowd.max_people, 1, 100'000,
       "a simulated moving cluster holds a uniform 1..max_people people (with crowd.deposit_per_person > 0)"},
      {"crowd.start_probability", &c.crowd.start_probability, 0.0, 1.0,
       "a moving crowd (with crowd.deposit_per_person > 0) starts from static clusters.* dirt: each free cell starts "
       "one with this probability"},
  };
}

std::vector<std::string> config_errors(const SimConfig& config) {
  SimConfig copy = config;
  std::vector<std::string> errors;
  for (const ConfigField& field : config_fields(copy)) {
    const double v = std::visit([](auto* p) { return static_cast<double>(*p); }, field.value);
    if (!(v >= field.min && v <= field.max)) {  // also rejects NaN
      errors.push_back(fmt::format("{} = {} is outside [{}, {}]", field.key, v, field.min, field.max));
    }
  }
  return errors;
}

void require_valid(const SimConfig& config) {
  const auto errors = config_errors(config);
  if (errors.empty()) return;
  std::string message = "invalid simulation config: ";
  for (std::size_t i = 0; i < errors.size(); ++i) {
    if (i) message += "; ";
    message += errors[i];
  }
  throw ConfigError(message);
}

}  // namespace railsan::sim
