#pragma once
#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "server_options.h"

namespace railsan::server {

// The exit status of a run whose robots did not play (ServerOptions::max_missing_fraction).
inline constexpr int kStatusMissingActions = 3;

// Runs the server until the episodes are done or `stop` is set. Returns the process exit status.
int run_server(const ServerOptions& options, const std::atomic<bool>& stop);

}  // namespace railsan::server
