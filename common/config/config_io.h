#pragma once
// The simulation config as YAML. Sections and keys are those of sim::config_fields(); an unknown
// section or key, a value of the wrong type or out of range is an error naming the file and key.
//
//   clusters:
//     probability: 0.02
//   spreading:
//     period_steps: 4
#include <filesystem>
#include <string>
#include <string_view>

#include "sim/sim_config.h"

namespace railsan::config {

// Defaults overlaid with the file's values; throws sim::ConfigError ("<file>: <problem>").
sim::SimConfig load_sim_config(const std::filesystem::path& path);

// Parses YAML text (for tests and for configs carried inside other documents). `origin` names the
// text in error messages.
sim::SimConfig parse_sim_config(const std::string& yaml_text, std::string_view origin);

// Applies one "section.key=value" override (the command line's --set); throws sim::ConfigError.
void apply_override(sim::SimConfig& config, std::string_view assignment);

// The config as commented YAML that load_sim_config reads back to the same values.
std::string to_yaml(const sim::SimConfig& config);

}  // namespace railsan::config
