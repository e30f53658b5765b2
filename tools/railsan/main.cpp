// railsan: the user's entry point.
#include <cstdlib>
#include <exception>

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>
#include <spdlog/cfg/helpers.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "commands.h"

int main(int argc, char** argv) {
  // One core per process: a run shares two cores with its agents; also keeps results repeatable.
  cv::setNumThreads(1);
  spdlog::set_default_logger(spdlog::stderr_color_mt("railsan"));
  spdlog::set_pattern("%^[%l]%$ %v");

  CLI::App app{"railsan: a swarm of cleaning robots that learns to sanitize a railway station"};
  app.require_subcommand(1);
  app.fallthrough();  // global options (--log-level) may follow the subcommand
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error or off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))
      ->capture_default_str();
  app.parse_complete_callback([&] { spdlog::set_level(spdlog::level::from_str(log_level)); });

  railsan::cli::add_run_command(app);
  railsan::cli::add_panel_command(app);
  railsan::cli::add_config_command(app);
  railsan::cli::add_map_command(app);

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
