// `--set section.key=value` overrides (railsan run/train/eval/..., railsan-server): every line of
// the input is one --set value, applied in order by config::apply_override, then the config is
// validated as WorldOptions::config() does. Bad input must give a sim::ConfigError.
#include <string>

#include "config/config_io.h"
#include "fuzz_support.h"

using namespace railsan;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text = fuzz::as_text(data, size);
  sim::SimConfig c;
  try {
    for (std::size_t start = 0; start <= text.size();) {
      const std::size_t nl = text.find('\n', start);
      const std::size_t end = nl == std::string_view::npos ? text.size() : nl;
      config::apply_override(c, text.substr(start, end - start));
      start = end + 1;
    }
    sim::require_valid(c);
  } catch (const sim::ConfigError&) {
  }
  return 0;
}
