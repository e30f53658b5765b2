#pragma once
// The subcommands of `railsan`, each registered on the CLI11 app with its own options.
#include <filesystem>
#include <string>
#include <vector>

#include "sim/episode.h"

#include <CLI/CLI.hpp>

namespace railsan::cli {

// Thrown by a command to end the program with a given status (e.g. 130 after Ctrl-C).
struct Exit {
  int code;
};

void add_run_command(CLI::App& app);
void add_train_command(CLI::App& app);
void add_eval_command(CLI::App& app);
void add_team_command(CLI::App& app);
void add_panel_command(CLI::App& app);
void add_config_command(CLI::App& app);
void add_map_command(CLI::App& app);
// `railsan map generate` (map_commands.cpp), on the `map` command.
CLI::App* add_map_generate_command(CLI::App& map);
void add_health_command(CLI::App& app);
void add_experiment_command(CLI::App& app);

// Where the shipped data (maps/) lives: $RAILSAN_DATA_DIR, else the source tree it was built from.
std::string data_dir();
std::string default_map_path();

// Checks that robots 0..robots-1 of a team folder have readable checkpoints of `preset`; throws
// (naming the file) otherwise.
void require_checkpoints(const std::filesystem::path& team_dir, int robots, const std::string& preset);

// The preset to play a team folder with: its team.json's, unless the user asked for one
// (`asked`: --dqn-preset was given), then `preset` (require_checkpoints names any mismatch). A
// shipped team may hold another member of the fast family (teams/termini-fast-8r: fast-mates).
// `say`: log the choice (for commands that have --dqn-preset).
std::string preset_for_team(const std::filesystem::path& team_dir, const std::string& preset, bool asked, bool say);

// The bodies to play a team folder with: its team.json's, or `asked` when they are the same (or
// the folder has no team.json); throws naming both when they differ.
std::vector<sim::RobotBody> bodies_for_team(const std::filesystem::path& team_dir, const std::vector<sim::RobotBody>& asked,
                                            const sim::SimConfig& config);

// Throws when `dir` already holds a run and `force` is not set (before any process starts).
void refuse_existing_run(const std::filesystem::path& dir, bool force);

struct LaunchOptions;
// Runs a server and agents over DDS with a progress bar; throws Exit unless it succeeded.
void run_distributed(const LaunchOptions& options, bool progress);

}  // namespace railsan::cli
