#pragma once
#include <atomic>
#include <cstdint>
#include <string>

namespace railsan::agent {

struct AgentOptions {
  int domain = 0;
  std::uint32_t id = 0;
  std::string policy = "greedy";
  std::string dqn_preset = "fast";
};

// Plays the episodes the server includes this agent in, until the server ends the run (exit 0) or
// `stop` is set (exit 130).
int run_agent(const AgentOptions& options, const std::atomic<bool>& stop);

}  // namespace railsan::agent
