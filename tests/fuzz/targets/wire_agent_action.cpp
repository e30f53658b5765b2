// railsan/agent_action as the server reads it: the sample's bytes, deserialized by
// AgentActionPubSubType, made into a server::ActionSample by protocol::from_msg as the server does, and offered
// to the LockstepCoordinator of an open step (run kRunId, episode 2, step 17, team [1, 3]) whose
// AgentRegistry knows agents 1 and 3: it is taken or rejected with a reason.
#include "lockstep.h"
#include "protocol/wire.h"
#include "wire_support.h"

using namespace railsan;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  msg::AgentAction a;
  if (!fuzz::deserialize<msg::AgentActionPubSubType>(data, size, a)) return 0;
  server::AgentRegistry registry;
  for (std::uint32_t id : {1u, fuzz::kAgentId}) {
    server::Hello h;
    h.agent_id = id;
    h.run_id = fuzz::kRunId;
    h.policy = "greedy";
    h.owner = id == fuzz::kAgentId ? fuzz::kOwner : "participant-of-agent-1";
    if (registry.offer(h, {1, 1})) __builtin_trap();
  }
  server::LockstepCoordinator step;
  step.begin(fuzz::kRunId, fuzz::kEpisode, fuzz::kStep, {1, fuzz::kAgentId});
  const server::ActionSample sample{protocol::from_msg(a), fuzz::kOwner};
  const auto r = step.offer(sample, registry);
  const auto actions = step.actions();
  if (!r && (!actions[1] || sample.action < 0 || sample.action > 7)) __builtin_trap();
  if (!r && !step.offer(sample, registry)) __builtin_trap();  // a second one for the step is refused
  return 0;
}
