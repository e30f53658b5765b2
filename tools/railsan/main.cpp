// railsan: the user's entry point.
#include <cstdlib>
#include <exception>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "app/process.h"
#include "commands.h"

int main(int argc, char** argv) {
  railsan::app::init_process("railsan");

  CLI::App app{"railsan: a swarm of cleaning robots that learns to sanitize a railway station"};
  app.require_subcommand(1);
  app.fallthrough();  // global options (--log-level) may follow the subcommand
  railsan::app::add_log_level_option(app);

  railsan::cli::add_run_command(app);
  railsan::cli::add_train_command(app);
  railsan::cli::add_eval_command(app);
  railsan::cli::add_team_command(app);
  railsan::cli::add_experiment_command(app);
  railsan::cli::add_panel_command(app);
  railsan::cli::add_config_command(app);
  railsan::cli::add_map_command(app);
  railsan::cli::add_health_command(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const railsan::cli::Exit& e) {
    return e.code;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
  return 0;
}
