#include "agent_options.h"

#include <CLI/CLI.hpp>

#include "app/declare.h"
#include "dqn/learner.h"
#include "runner/policies.h"

namespace railsan::agent {

// railsan-agent's options, in the order its --help shows them.
template <typename V>
void declare(V& v, AgentOptions& o) {
  v.option("--id", o.id, "this robot's agent id (unique in the fleet)").required().check(CLI::Range(0, 65535));
  v.option("--policy", o.policy, "a baseline (random, greedy, planner, sweep, lookahead) or dqn (learns online from its rewards)")
      .check(CLI::IsMember(runner::robot_policy_names())).capture_default_str();
  v.option("--dqn-preset", o.dqn_preset, "dqn: hyperparameter preset").check(CLI::IsMember(dqn::preset_names()))
      .capture_default_str();
  v.option("--load", o.load_dir, "dqn: team folder to start from (agent-<id>.ckpt, and agent-<id>.replay if present)");
  v.option("--save", o.save_dir, "dqn: team folder to write checkpoints to");
  v.option("--checkpoint-every", o.checkpoint_every, "dqn: episodes between checkpoints (0: only at the end)")
      .check(CLI::Range(0, 1'000'000)).capture_default_str();
  v.flag("--save-replay", o.save_replay, "dqn: at the end, also write the replay buffer (for an exact resume)");
  v.flag("--eval", o.eval, "dqn: act greedily and do not learn; needs a checkpoint in --load");
  v.option("--footprint", o.footprint_radius_cells,
           "this robot's footprint radius in cells (side 2r+1; -1: the server's cleaning.footprint_radius_cells)")
      .check(CLI::Range(-1, 10)).capture_default_str();
  v.option("--speed", o.speed_cells, "cells this robot moves per step").check(CLI::Range(1, 5)).capture_default_str();
  v.option("--heartbeat", o.heartbeat, "rewrite this file every second while running (for `railsan health`)");
  v.option("--domain", o.domain, "DDS domain id").check(CLI::Range(0, 232)).capture_default_str();
  v.option("--security", o.security_dir,
           "run with DDS-Security from this folder (deploy/security/make-pki.sh), as identity agent-<id>");
  v.option("--identity", o.identity, "with --security: run as this identity of the folder instead of agent-<id>")
      .needs("--security");
  v.flag("--ros2", o.ros2, "also publish this robot's goal to ROS 2 (/railsan/robot_<id>/goal; docs/ros2.md)");
  v.option("--ros-domain", o.ros_domain, "ROS 2 domain of --ros2 (default: ROS_DOMAIN_ID, or 0)")
      .check(CLI::Range(0, 232)).needs("--ros2");
}

// The declaration as a value, for app::add_declared and app::argv_of.
constexpr auto kDeclare = [](auto& v, AgentOptions& o) { declare(v, o); };

void AgentOptions::add_to(CLI::App& app) { app::add_declared(app, *this, kDeclare); }
void AgentOptions::add_to(CLI::App& app, const std::vector<std::string>& only) { app::add_declared(app, *this, kDeclare, only); }
std::vector<std::string> AgentOptions::to_argv() const { return app::argv_of(*this, kDeclare); }

}  // namespace railsan::agent
