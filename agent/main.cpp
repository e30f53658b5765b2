// railsan-agent: one robot. Receives the station map and the heatmap from railsan-server over DDS and
// answers each step with its policy's action.
#include <exception>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "agent_app.h"
#include "app/process.h"

int main(int argc, char** argv) {
  railsan::app::init_process("railsan-agent");
  railsan::agent::AgentOptions o;
  CLI::App app{"railsan-agent: one cleaning robot; joins a railsan-server over DDS"};
  o.add_to(app);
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
