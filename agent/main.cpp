// railsan-agent: one robot. Receives the station map and the heatmap from railsan-server over DDS and
// answers each step with its policy's action.
#include <atomic>
#include <csignal>
#include <exception>

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "agent_app.h"
#include "policy/policy.h"

namespace {
std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }
}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(1);
  spdlog::set_default_logger(spdlog::stderr_color_mt("railsan-agent"));
  spdlog::set_pattern("%^[%l]%$ %v");
  railsan::agent::AgentOptions o;
  std::string log_level = "info";
  CLI::App app{"railsan-agent: one cleaning robot; joins a railsan-server over DDS"};
  app.add_option("--id", o.id, "this robot's agent id (unique in the fleet)")->required()->check(CLI::Range(0, 65535));
  app.add_option("--policy", o.policy, "random or greedy")->check(CLI::IsMember(railsan::policy::policy_names()))
      ->capture_default_str();
  app.add_option("--domain", o.domain, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error or off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::from_str(log_level));
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    return railsan::agent::run_agent(o, g_stop);
  } catch (const std::exception& e) {
    spdlog::error("agent {}: {}", o.id, e.what());
    return 1;
  }
}
