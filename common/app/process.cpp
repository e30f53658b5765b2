#include "app/process.h"

#include <csignal>
#include <cstdlib>
#include <memory>

#include <opencv2/core.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

namespace railsan::app {
namespace {
std::atomic<bool> g_stop{false};
extern "C" void on_stop_signal(int) { g_stop.store(true); }
}  // namespace

void init_process(const std::string& logger_name) {
  cv::setNumThreads(1);
  spdlog::set_default_logger(spdlog::stderr_color_mt(logger_name));
  spdlog::set_pattern("%^[%l]%$ %v");
#if defined(__x86_64__) && defined(__AVX2__)
  // Built for x86-64-v3 (CMake RAILSAN_CPU): say so plainly instead of dying of SIGILL later.
  __builtin_cpu_init();
  if (!__builtin_cpu_supports("avx2") || !__builtin_cpu_supports("fma")) {
    spdlog::error("{}: this build needs a CPU with AVX2 and FMA (x86-64-v3), and this one has not; rebuild with "
                  "cmake -DRAILSAN_CPU=x86-64", logger_name);
    std::exit(2);
  }
#endif
}

void add_log_level_option(CLI::App& app) {
  auto level = std::make_shared<std::string>("info");
  app.add_option("--log-level", *level, "trace, debug, info, warn, error or off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))
      ->capture_default_str();
  app.parse_complete_callback([level] { spdlog::set_level(spdlog::level::from_str(*level)); });
}

std::string log_level_name() {
  const auto level = spdlog::get_level();
  return level == spdlog::level::warn ? "warn" : std::string(spdlog::level::to_string_view(level).data());
}

const std::atomic<bool>& stop_requested() {
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  return g_stop;
}

}  // namespace railsan::app
