#include "agent_options.h"

#include <CLI/CLI.hpp>

#include "app/argv.h"
#include "dqn/learner.h"
#include "runner/policies.h"

namespace railsan::agent {

CLI::Option* add_dqn_preset_option(CLI::App& app, std::string& preset) {
  return app.add_option("--dqn-preset", preset, "dqn: hyperparameter preset")
      ->check(CLI::IsMember(dqn::preset_names()))->capture_default_str();
}

void AgentOptions::add_to(CLI::App& app) {
  app.add_option("--id", id, "this robot's agent id (unique in the fleet)")->required()->check(CLI::Range(0, 65535));
  app.add_option("--policy", policy, "random, greedy or dqn (learns online from its rewards)")
      ->check(CLI::IsMember(runner::robot_policy_names()))->capture_default_str();
  add_dqn_preset_option(app, dqn_preset);
  app.add_option("--load", load_dir, "dqn: team folder to start from (agent-<id>.ckpt, and agent-<id>.replay if present)");
  app.add_option("--save", save_dir, "dqn: team folder to write checkpoints to");
  app.add_option("--checkpoint-every", checkpoint_every, "dqn: episodes between checkpoints (0: only at the end)")
      ->check(CLI::Range(0, 1'000'000))->capture_default_str();
  app.add_flag("--save-replay", save_replay, "dqn: at the end, also write the replay buffer (for an exact resume)");
  app.add_flag("--eval", eval, "dqn: act greedily and do not learn; needs a checkpoint in --load");
  app.add_option("--footprint", footprint_radius_cells,
                 "this robot's footprint radius in cells (side 2r+1; -1: the server's cleaning.footprint_radius_cells)")
      ->check(CLI::Range(-1, 10))->capture_default_str();
  app.add_option("--speed", speed_cells, "cells this robot moves per step")->check(CLI::Range(1, 5))->capture_default_str();
  app.add_option("--heartbeat", heartbeat, "rewrite this file every second while running (for `railsan health`)");
  app.add_option("--domain", domain, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
  app.add_option("--security", security_dir,
                 "run with DDS-Security from this folder (deploy/security/make-pki.sh), as identity agent-<id>");
  app.add_option("--identity", identity, "with --security: run as this identity of the folder instead of agent-<id>")
      ->needs("--security");
}

std::vector<std::string> AgentOptions::to_argv() const {
  const AgentOptions d;
  app::ArgvBuilder a;
  a.value("--id", id)
      .unless_default("--policy", policy, d.policy)
      .unless_default("--dqn-preset", dqn_preset, d.dqn_preset)
      .unless_default("--load", load_dir, d.load_dir)
      .unless_default("--save", save_dir, d.save_dir)
      .unless_default("--checkpoint-every", checkpoint_every, d.checkpoint_every)
      .flag("--save-replay", save_replay)
      .flag("--eval", eval)
      .unless_default("--footprint", footprint_radius_cells, d.footprint_radius_cells)
      .unless_default("--speed", speed_cells, d.speed_cells)
      .unless_default("--heartbeat", heartbeat, d.heartbeat)
      .unless_default("--domain", domain, d.domain)
      .unless_default("--security", security_dir, d.security_dir)
      .unless_default("--identity", identity, d.identity);
  return a.take();
}

}  // namespace railsan::agent
