#pragma once
#include <atomic>
#include <cstdint>
#include <string>

#include "agent_options.h"

namespace railsan::agent {

// Plays the episodes the server includes this agent in, until the server ends the run (exit 0) or
// `stop` is set (exit 130).
int run_agent(const AgentOptions& options, const std::atomic<bool>& stop);

}  // namespace railsan::agent
