// railsan-server: the central heatmap server. Owns the station, the heatmap and the episodes; agents
// join over DDS. Started by `railsan run`, or by hand (docs/dds.md).
#include <exception>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "app/process.h"
#include "server_app.h"

int main(int argc, char** argv) {
  railsan::app::init_process("railsan-server");
  railsan::server::ServerOptions o;
  CLI::App app{"railsan-server: the heatmap server; agents (railsan-agent) join over DDS"};
  app.add_option("--domain", o.domain, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
  app.add_option("--map", o.map_path, "station map (ROS map_server YAML)")->required();
  app.add_option("--config", o.config_path, "simulation config YAML");
  app.add_option("--set", o.overrides, "override one config value (repeatable)");
  app.add_option("--agents", o.min_agents, "agents to wait for before the first episode")->check(CLI::Range(0, 254))
      ->capture_default_str();
  app.add_option("--episodes", o.episodes, "episodes to run")->check(CLI::Range(1, 1'000'000))->capture_default_str();
  app.add_option("--first-episode", o.first_episode, "number of the first episode (its seed follows from it)")
      ->check(CLI::Range(1, 1'000'000'000))->capture_default_str();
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
  app.add_option("--crowd", o.crowd,
                 "sim: the config's simulated clusters; wifi: the clusters railsan-wifi publishes (railsan/clusters), "
                 "folded in at step 0 and every crowd.update_period_steps")
      ->check(CLI::IsMember({"sim", "wifi"}))->capture_default_str();
  app.add_option("--max-missing-fraction", o.max_missing_fraction,
                 "lockstep: fail the run (exit status 3) when more than this fraction of its steps went without "
                 "every robot's action")
      ->check(CLI::Range(0.0, 1.0))->capture_default_str();
  app.add_option("--keep-samples", o.keep_samples,
                 "heatmap frames and results per agent the writers keep for a lagging reader (0: 2 and 1); an "
                 "observer that must see every step sets this to its reader's depth (docs/dds.md)")
      ->check(CLI::Range(0, 100'000))->capture_default_str();
  app.add_option("--tick-ms", o.tick_ms, "realtime: step period")->check(CLI::Range(1, 3'600'000))->capture_default_str();
  app.add_option("--max-agents", o.max_agents,
                 "refuse the hello of a new agent while this many are alive (fleet_full; 0: no limit)")
      ->check(CLI::Range(0, 512))->capture_default_str();
  app.add_option("--join-timeout", o.join_timeout_s, "seconds to wait for the agents")->check(CLI::Range(1, 86'400))
      ->capture_default_str();
  app.add_flag("--resume", o.resume,
               "go on from the run folder's server-state.bin if it holds a state of this run (after a crash or a "
               "restart); without one, start afresh");
  app.add_option("--persist-every", o.persist_every, "steps between two saves of the server's state (0: never)")
      ->check(CLI::Range(0, 1'000'000))->capture_default_str();
  app.add_option("--heartbeat", o.heartbeat, "rewrite this file every second while running (for `railsan health`)");
  app.add_flag("--progress", o.progress, "print machine-readable progress lines on stdout");
  app.add_option("--security", o.security_dir,
                 "run with DDS-Security from this folder (deploy/security/make-pki.sh), as identity 'server'");
  railsan::app::add_log_level_option(app);
  CLI11_PARSE(app, argc, argv);
  if (o.max_agents > 0 && o.max_agents < o.min_agents) {
    spdlog::error("--max-agents {} is below --agents {}: the first episode could never start", o.max_agents, o.min_agents);
    return 1;
  }
  try {
    return railsan::server::run_server(o, railsan::app::stop_requested());
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
