// railsan-agent: one robot. Receives the station map and the heatmap from railsan-server over DDS and
// answers each step with its policy's action.
#include <exception>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "agent_app.h"
#include "app/process.h"
#include "dqn/learner.h"
#include "runner/policies.h"

int main(int argc, char** argv) {
  railsan::app::init_process("railsan-agent");
  railsan::agent::AgentOptions o;
  CLI::App app{"railsan-agent: one cleaning robot; joins a railsan-server over DDS"};
  app.add_option("--id", o.id, "this robot's agent id (unique in the fleet)")->required()->check(CLI::Range(0, 65535));
  app.add_option("--policy", o.policy, "random, greedy or dqn (learns online from its rewards)")
      ->check(CLI::IsMember(railsan::runner::robot_policy_names()))->capture_default_str();
  app.add_option("--dqn-preset", o.dqn_preset, "dqn: hyperparameter preset")
      ->check(CLI::IsMember(railsan::dqn::preset_names()))->capture_default_str();
  app.add_option("--load", o.load_dir, "dqn: team folder to start from (agent-<id>.ckpt, and agent-<id>.replay if present)");
  app.add_option("--save", o.save_dir, "dqn: team folder to write checkpoints to");
  app.add_option("--checkpoint-every", o.checkpoint_every, "dqn: episodes between checkpoints (0: only at the end)")
      ->check(CLI::Range(0, 1'000'000))->capture_default_str();
  app.add_flag("--save-replay", o.save_replay, "dqn: at the end, also write the replay buffer (for an exact resume)");
  app.add_flag("--eval", o.eval, "dqn: act greedily and do not learn; needs a checkpoint in --load");
  app.add_option("--footprint", o.footprint_radius_cells,
                 "this robot's footprint radius in cells (side 2r+1; -1: the server's cleaning.footprint_radius_cells)")
      ->check(CLI::Range(-1, 10))->capture_default_str();
  app.add_option("--speed", o.speed_cells, "cells this robot moves per step")->check(CLI::Range(1, 5))->capture_default_str();
  app.add_option("--heartbeat", o.heartbeat, "rewrite this file every second while running (for `railsan health`)");
  app.add_option("--domain", o.domain, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
  app.add_option("--security", o.security_dir,
                 "run with DDS-Security from this folder (deploy/security/make-pki.sh), as identity agent-<id>");
  app.add_option("--identity", o.identity, "with --security: run as this identity of the folder instead of agent-<id>")
      ->needs("--security");
  railsan::app::add_log_level_option(app);
  CLI11_PARSE(app, argc, argv);
  if ((o.eval || !o.load_dir.empty() || !o.save_dir.empty()) && o.policy != "dqn") {
    spdlog::error("agent {}: --eval, --load and --save are for --policy dqn (this agent runs {})", o.id, o.policy);
    return 2;
  }
  if (o.eval && o.load_dir.empty()) {
    spdlog::error("agent {}: --eval needs --load TEAM_DIR (the checkpoints to evaluate)", o.id);
    return 2;
  }
  try {
    return railsan::agent::run_agent(o, railsan::app::stop_requested());
  } catch (const std::exception& e) {
    spdlog::error("agent {}: {}", o.id, e.what());
    return 1;
  }
}
