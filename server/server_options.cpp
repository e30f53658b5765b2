#include "server_options.h"

#include <stdexcept>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "app/declare.h"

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

// railsan-server's options, in the order its --help shows them.
template <typename V>
void declare(V& v, ServerOptions& o) {
  v.option("--domain", o.domain, "DDS domain id").check(CLI::Range(0, 232)).capture_default_str();
  v.option("--map", o.map_path, "station map (ROS map_server YAML)").required();
  v.option("--config", o.config_path, "simulation config YAML");
  v.option("--set", o.overrides, "override one config value (repeatable)");
  v.option("--agents", o.min_agents, "agents to wait for before the first episode").check(CLI::Range(0, 254))
      .capture_default_str();
  v.option("--episodes", o.episodes, "episodes to run").check(CLI::Range(1, 1'000'000)).capture_default_str();
  v.option("--first-episode", o.first_episode, "number of the first episode (its seed follows from it)")
      .check(CLI::Range(1, 1'000'000'000)).capture_default_str();
  v.option("--seed", o.seed, "run seed (episode e uses a seed derived from it)").check(app::decimal_digits())
      .capture_default_str();
  v.option("--out", o.out, "run folder").required();
  v.flag("--force", o.force, "replace the run files of an existing run folder");
  v.option("--frame-every", o.frame_every_steps, "PNG frame every K steps (0: first and last only)")
      .check(CLI::Range(0, 1'000'000)).capture_default_str();
  v.option("--cell-px", o.cell_px, "pixels per cell in frames").check(CLI::Range(1, 32)).capture_default_str();
  v.choice("--mode", o.mode, "lockstep (wait for every agent) or realtime (fixed tick)", {"lockstep", "realtime"},
           parse_mode);
  v.option("--action-timeout-ms", o.action_timeout_ms, "lockstep: how long a step waits for a silent agent")
      .check(CLI::Range(1, 3'600'000)).capture_default_str();
  v.choice("--crowd", o.crowd,
           "sim: the config's simulated clusters; wifi: the clusters railsan-wifi publishes (railsan/clusters), folded "
           "in at step 0 and every crowd.update_period_steps",
           {"sim", "wifi"}, parse_crowd_kind);
  v.option("--max-missing-fraction", o.max_missing_fraction,
           "lockstep: fail the run (exit status 3) when more than this fraction of its steps went without every "
           "robot's action")
      .check(CLI::Range(0.0, 1.0)).capture_default_str();
  v.option("--keep-samples", o.keep_samples,
           "heatmap frames and results per agent the writers keep for a lagging reader (0: 2 and 1); an observer that "
           "must see every step sets this to its reader's depth (docs/dds.md)")
      .check(CLI::Range(0, 100'000)).capture_default_str();
  v.option("--tick-ms", o.tick_ms, "realtime: the step period").check(CLI::Range(1, 3'600'000)).capture_default_str();
  v.option("--max-agents", o.max_agents, "refuse the hello of a new agent while this many are alive (fleet_full; 0: no limit)")
      .check(CLI::Range(0, 512)).capture_default_str();
  v.option("--join-timeout", o.join_timeout_s, "seconds to wait for the agents").check(CLI::Range(1, 86'400))
      .capture_default_str();
  v.flag("--resume", o.resume,
         "go on from the run folder's server-state.bin if it holds a state of this run (after a crash or a restart); "
         "without one, start afresh");
  v.option("--persist-every", o.persist_every, "steps between two saves of the server's state (0: never)")
      .check(CLI::Range(0, 1'000'000)).capture_default_str();
  v.option("--heartbeat", o.heartbeat, "rewrite this file every second while running (for `railsan health`)");
  v.flag("--progress", o.progress, "print machine-readable progress lines on stdout");
  v.option("--security", o.security_dir,
           "run with DDS-Security from this folder (deploy/security/make-pki.sh), as identity 'server'");
  v.flag("--ros2", o.ros2,
         "also publish the map, the heatmap and the robots to ROS 2 (/railsan/map, /railsan/heatmap, /railsan/robots; "
         "docs/ros2.md)");
  v.option("--ros-domain", o.ros_domain, "ROS 2 domain of --ros2 (default: ROS_DOMAIN_ID, or 0)")
      .check(CLI::Range(0, 232)).needs("--ros2");
}

// The declaration as a value, for app::add_declared and app::argv_of.
constexpr auto kDeclare = [](auto& v, ServerOptions& o) { declare(v, o); };

void ServerOptions::add_to(CLI::App& app) { app::add_declared(app, *this, kDeclare); }
void ServerOptions::add_to(CLI::App& app, const std::vector<std::string>& only) { app::add_declared(app, *this, kDeclare, only); }
std::vector<std::string> ServerOptions::to_argv() const { return app::argv_of(*this, kDeclare); }

}  // namespace railsan::server
