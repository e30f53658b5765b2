#include "server_options.h"

#include <stdexcept>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "app/argv.h"
#include "app/enum_option.h"

namespace railsan::server {

std::string_view to_string(Mode m) { return m == Mode::lockstep ? "lockstep" : "realtime"; }
std::string_view to_string(CrowdKind c) { return c == CrowdKind::sim ? "sim" : "wifi"; }

Mode parse_mode(std::string_view text) {
  if (text == "lockstep") return Mode::lockstep;
  if (text == "realtime") return Mode::realtime;
  throw std::invalid_argument(fmt::format("--mode {}: expected lockstep or realtime", text));
}

CrowdKind parse_crowd_kind(std::string_view text) {
  if (text == "sim") return CrowdKind::sim;
  if (text == "wifi") return CrowdKind::wifi;
  throw std::invalid_argument(fmt::format("--crowd {}: expected sim or wifi", text));
}

CLI::Option* add_episodes_option(CLI::App& app, int& episodes) {
  return app.add_option("--episodes", episodes, "episodes to run")->check(CLI::Range(1, 1'000'000))->capture_default_str();
}

CLI::Option* add_cell_px_option(CLI::App& app, int& cell_px) {
  return app.add_option("--cell-px", cell_px, "pixels per cell in frames")->check(CLI::Range(1, 32))->capture_default_str();
}

CLI::Option* add_force_option(CLI::App& app, bool& force) {
  return app.add_flag("--force", force, "replace the run files of an existing run folder");
}

void ServerOptions::add_to(CLI::App& app) {
  app.add_option("--domain", domain, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
  app.add_option("--map", map_path, "station map (ROS map_server YAML)")->required();
  app.add_option("--config", config_path, "simulation config YAML");
  app.add_option("--set", overrides, "override one config value (repeatable)");
  app.add_option("--agents", min_agents, "agents to wait for before the first episode")->check(CLI::Range(0, 254))
      ->capture_default_str();
  add_episodes_option(app, episodes);
  app.add_option("--first-episode", first_episode, "number of the first episode (its seed follows from it)")
      ->check(CLI::Range(1, 1'000'000'000))->capture_default_str();
  app.add_option("--seed", seed, "run seed")->capture_default_str();
  app.add_option("--out", out, "run folder")->required();
  add_force_option(app, force);
  app.add_option("--frame-every", frame_every_steps, "PNG frame every K steps (0: first and last)")
      ->check(CLI::Range(0, 1'000'000))->capture_default_str();
  add_cell_px_option(app, cell_px);
  app::add_enum_option(app, "--mode", mode, "lockstep (wait for every agent) or realtime (fixed tick)",
                       {"lockstep", "realtime"}, parse_mode);
  app.add_option("--action-timeout-ms", action_timeout_ms, "lockstep: wait this long for a silent agent")
      ->check(CLI::Range(1, 3'600'000))->capture_default_str();
  app::add_enum_option(app, "--crowd", crowd,
                       "sim: the config's simulated clusters; wifi: the clusters railsan-wifi publishes "
                       "(railsan/clusters), folded in at step 0 and every crowd.update_period_steps",
                       {"sim", "wifi"}, parse_crowd_kind);
  app.add_option("--max-missing-fraction", max_missing_fraction,
                 "lockstep: fail the run (exit status 3) when more than this fraction of its steps went without "
                 "every robot's action")
      ->check(CLI::Range(0.0, 1.0))->capture_default_str();
  app.add_option("--keep-samples", keep_samples,
                 "heatmap frames and results per agent the writers keep for a lagging reader (0: 2 and 1); an "
                 "observer that must see every step sets this to its reader's depth (docs/dds.md)")
      ->check(CLI::Range(0, 100'000))->capture_default_str();
  app.add_option("--tick-ms", tick_ms, "realtime: step period")->check(CLI::Range(1, 3'600'000))->capture_default_str();
  app.add_option("--max-agents", max_agents,
                 "refuse the hello of a new agent while this many are alive (fleet_full; 0: no limit)")
      ->check(CLI::Range(0, 512))->capture_default_str();
  app.add_option("--join-timeout", join_timeout_s, "seconds to wait for the agents")->check(CLI::Range(1, 86'400))
      ->capture_default_str();
  app.add_flag("--resume", resume,
               "go on from the run folder's server-state.bin if it holds a state of this run (after a crash or a "
               "restart); without one, start afresh");
  app.add_option("--persist-every", persist_every, "steps between two saves of the server's state (0: never)")
      ->check(CLI::Range(0, 1'000'000))->capture_default_str();
  app.add_option("--heartbeat", heartbeat, "rewrite this file every second while running (for `railsan health`)");
  app.add_flag("--progress", progress, "print machine-readable progress lines on stdout");
  app.add_option("--security", security_dir,
                 "run with DDS-Security from this folder (deploy/security/make-pki.sh), as identity 'server'");
}

std::vector<std::string> ServerOptions::to_argv() const {
  const ServerOptions d;
  app::ArgvBuilder a;
  a.unless_default("--domain", domain, d.domain)
      .value("--map", map_path)
      .unless_default("--config", config_path, d.config_path)
      .each("--set", overrides)
      .unless_default("--agents", min_agents, d.min_agents)
      .unless_default("--episodes", episodes, d.episodes)
      .unless_default("--first-episode", first_episode, d.first_episode)
      .unless_default("--seed", seed, d.seed)
      .value("--out", out)
      .flag("--force", force)
      .unless_default("--frame-every", frame_every_steps, d.frame_every_steps)
      .unless_default("--cell-px", cell_px, d.cell_px)
      .unless_default("--mode", std::string(to_string(mode)), std::string(to_string(d.mode)))
      .unless_default("--action-timeout-ms", action_timeout_ms, d.action_timeout_ms)
      .unless_default("--crowd", std::string(to_string(crowd)), std::string(to_string(d.crowd)))
      .unless_default("--max-missing-fraction", max_missing_fraction, d.max_missing_fraction)
      .unless_default("--keep-samples", keep_samples, d.keep_samples)
      .unless_default("--tick-ms", tick_ms, d.tick_ms)
      .unless_default("--max-agents", max_agents, d.max_agents)
      .unless_default("--join-timeout", join_timeout_s, d.join_timeout_s)
      .flag("--resume", resume)
      .unless_default("--persist-every", persist_every, d.persist_every)
      .unless_default("--heartbeat", heartbeat, d.heartbeat)
      .flag("--progress", progress)
      .unless_default("--security", security_dir, d.security_dir);
  return a.take();
}

}  // namespace railsan::server
