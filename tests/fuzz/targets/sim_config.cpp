// Simulation config YAML (`--config`): config::parse_sim_config is what load_sim_config calls on
// the file's text. Bad input must give a sim::ConfigError; a config it returns must be valid.
#include <string>

#include "config/config_io.h"
#include "fuzz_support.h"

using namespace railsan;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const sim::SimConfig c = config::parse_sim_config(std::string(fuzz::as_text(data, size)), "fuzz.yaml");
    if (!sim::config_errors(c).empty()) __builtin_trap();
    // What `railsan config` prints must read back to the same values.
    const sim::SimConfig again = config::parse_sim_config(config::to_yaml(c), "to_yaml");
    if (config::to_yaml(again) != config::to_yaml(c)) __builtin_trap();
  } catch (const sim::ConfigError&) {
  }
  return 0;
}
