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
  o.add_to(app);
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
