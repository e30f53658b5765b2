#pragma once
// What every railsan binary does at start: one OpenCV thread (a run shares two cores among many
// processes, and it keeps results repeatable), levelled logs on stderr, a --log-level option, and
// SIGINT/SIGTERM turned into a stop request.
#include <atomic>
#include <string>

#include <CLI/CLI.hpp>

namespace railsan::app {

void init_process(const std::string& logger_name);

// Adds --log-level to `app`; the level is applied as soon as the command line is parsed.
void add_log_level_option(CLI::App& app);

// The level in force, spelled as --log-level takes it (to pass on to child processes).
std::string log_level_name();

// Installs the SIGINT/SIGTERM handlers; the flag turns true on either.
const std::atomic<bool>& stop_requested();

}  // namespace railsan::app
