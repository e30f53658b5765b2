#pragma once
// The robot's policy as the agent process makes it, and the files a learner keeps: its checkpoint
// in a team folder (loaded at the first episode, written every few episodes and at the end) and
// what it reports in its telemetry. Free of DDS; agent_app.cpp wires it to AgentCore.
#include <cstdint>

#include "agent_core.h"
#include "agent_app.h"  // AgentOptions

namespace railsan::dqn {
class DqnPolicy;
}

namespace railsan::agent {

class RobotLearner {
 public:
  explicit RobotLearner(const AgentOptions& options) : opt_(options) {}

  // The policy of options.policy; a learner starts from the checkpoint in options.load_dir when
  // there is one (evaluation requires one). Throws on a checkpoint that cannot be read.
  RobotPolicy make(const PolicyRequest& request);
  // Writes the checkpoint (at the end, also the replay when asked). Only learning robots do;
  // `map` null (no map held): nothing to say where it was trained, so nothing is written.
  void save(const SaveCheckpoint& request, const sim::StationMap* map);
  // What a learner reports with every finished episode, into its telemetry: loss, mean_q,
  // epsilon, env_steps and train_steps (NaN and 0 for a policy that does not learn).
  void report(protocol::AgentTelemetry& telemetry) const;

 private:
  void load(const sim::StationMap& map);

  AgentOptions opt_;
  dqn::DqnPolicy* dqn_ = nullptr;  // the policy made, when it is a learner
  int footprint_radius_ = 1;
  std::uint64_t episodes_before_ = 0;  // played before the checkpoint this learner started from
};

}  // namespace railsan::agent
