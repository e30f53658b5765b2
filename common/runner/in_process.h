#pragma once
// Drives episodes of the simulation with one policy per robot, all in this process. It is the
// reference that the distributed runtime must reproduce step for step.
#include <atomic>
#include <functional>
#include <memory>
#include <vector>

#include "policy/policy.h"
#include "runner/policies.h"
#include "runner/run_options.h"
#include "sim/episode.h"

namespace railsan::runner {

// Every robot's next action: each policy sees the priority map as it crosses the wire (16-bit,
// protocol::observed_priority) and its own cell, exactly as a railsan-agent process does.
std::vector<sim::Action> act_all(const sim::Episode& episode, std::vector<std::unique_ptr<policy::Policy>>& policies);

// Runs the episodes; writes rows and frames to `folder` when given; calls `on_step` after every
// step; stops after the current step once `stop` becomes true.
RunResult run_in_process(const RunOptions& options, runlog::RunFolder* folder,
                         const std::function<void(const Progress&)>& on_step, const std::atomic<bool>* stop);

// The same with the caller's policies (one per robot), which keep what they learned: train with
// one call, then evaluate with another.
RunResult run_in_process(const RunOptions& options, runlog::RunFolder* folder,
                         const std::function<void(const Progress&)>& on_step, const std::atomic<bool>* stop,
                         std::vector<std::unique_ptr<policy::Policy>>& policies);

}  // namespace railsan::runner
