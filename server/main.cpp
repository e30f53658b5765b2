// railsan-server: the central heatmap server. Owns the station, the heatmap and the episodes; agents
// join over DDS. Started by `railsan run`, or by hand (docs/dds.md).
#include <atomic>
#include <csignal>
#include <exception>

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "server_app.h"

namespace {
std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }
}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(1);
  spdlog::set_default_logger(spdlog::stderr_color_mt("railsan-server"));
  spdlog::set_pattern("%^[%l]%$ %v");
  railsan::server::ServerOptions o;
  CLI::App app{"railsan-server: the heatmap server; agents (railsan-agent) join over DDS"};
  std::string log_level = "info";
  app.add_option("--domain", o.domain, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
  app.add_option("--map", o.map_path, "station map (ROS map_server YAML)")->required();
  app.add_option("--config", o.config_path, "simulation config YAML");
  app.add_option("--set", o.overrides, "override one config value (repeatable)");
  app.add_option("--agents", o.min_agents, "agents to wait for before the first episode")->check(CLI::Range(0, 254))
      ->capture_default_str();
  app.add_option("--episodes", o.episodes, "episodes to run")->check(CLI::Range(1, 1'000'000))->capture_default_str();
  app.add_option("--seed", o.seed, "run seed")->capture_default_str();
  app.add_option("--out", o.out, "run folder")->required();
  app.add_flag("--force", o.force, "replace the run files of an existing run folder");
  app.add_option("--frame-every", o.frame_every_steps, "PNG frame every K steps (0: first and last)")
      ->check(CLI::Range(0, 1'000'000))->capture_default_str();
  app.add_option("--cell-px", o.cell_px, "pixels per cell in frames")->check(CLI::Range(1, 32))->capture_default_str();
  app.add_option("--mode", o.mode, "lockstep (wait for every agent) or realtime (fixed tick)")
      ->check(CLI::IsMember({"lockstep", "realtime"}))->capture_default_str();
  app.add_option("--action-timeout-ms", o.action_timeout_ms, "lockstep: wait this long for a silent agent")
      ->check(CLI::Range(1, 3'600'000))->capture_default_str();
  app.add_option("--tick-ms", o.tick_ms, "realtime: step period")->check(CLI::Range(1, 3'600'000))->capture_default_str();
  app.add_option("--join-timeout", o.join_timeout_s, "seconds to wait for the agents")->check(CLI::Range(1, 86'400))
      ->capture_default_str();
  app.add_flag("--progress", o.progress, "print machine-readable progress lines on stdout");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error or off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::from_str(log_level));
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    return railsan::server::run_server(o, g_stop);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
