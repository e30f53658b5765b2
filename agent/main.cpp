// railsan-agent: one robot. Receives the station map and the heatmap from railsan-server over DDS and
// answers each step with its policy's action.
#include <exception>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "agent_app.h"
#include "app/process.h"
#include "runner/in_process.h"

int main(int argc, char** argv) {
  railsan::app::init_process("railsan-agent");
  railsan::agent::AgentOptions o;
  CLI::App app{"railsan-agent: one cleaning robot; joins a railsan-server over DDS"};
  app.add_option("--id", o.id, "this robot's agent id (unique in the fleet)")->required()->check(CLI::Range(0, 65535));
  app.add_option("--policy", o.policy, "random, greedy or dqn (learns online from its rewards)")
      ->check(CLI::IsMember(railsan::runner::robot_policy_names()))->capture_default_str();
  app.add_option("--dqn-preset", o.dqn_preset, "dqn: hyperparameter preset")
      ->check(CLI::IsMember({"fast", "paper", "small"}))->capture_default_str();
  app.add_option("--domain", o.domain, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
  railsan::app::add_log_level_option(app);
  CLI11_PARSE(app, argc, argv);
  try {
    return railsan::agent::run_agent(o, railsan::app::stop_requested());
  } catch (const std::exception& e) {
    spdlog::error("agent {}: {}", o.id, e.what());
    return 1;
  }
}
