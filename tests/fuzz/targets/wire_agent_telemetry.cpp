// railsan/agent_telemetry as the server reads it: the sample's bytes, deserialized by
// AgentTelemetryPubSubType; the server counts a row only from a registered agent's own participant,
// of its run, for an episode it played (the checks of ServerCore::on_telemetry, repeated here: they are
// member state), and writes the numbers as telemetry.csv does (non-finite values as empty fields).
#include <set>

#include <fmt/format.h>

#include "lockstep.h"
#include "protocol/wire.h"
#include "wire_support.h"

using namespace railsan;

namespace {
std::string csv_number(double v) { return std::isfinite(v) ? fmt::format("{:.9g}", v) : std::string(); }
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  msg::AgentTelemetry m;
  if (!fuzz::deserialize<msg::AgentTelemetryPubSubType>(data, size, m)) return 0;
  const protocol::AgentTelemetry t = protocol::from_msg(m);
  server::AgentRegistry registry;
  server::Hello h;
  h.agent_id = fuzz::kAgentId;
  h.run_id = fuzz::kRunId;
  h.policy = "greedy";
  h.owner = fuzz::kOwner;
  if (registry.offer(h, {1, 1})) __builtin_trap();
  static const std::set<std::uint32_t> played{1, fuzz::kEpisode};
  std::set<std::pair<std::uint32_t, std::uint32_t>> seen;
  const server::AgentInfo* info = registry.find(t.agent_id);
  const bool known = info && info->owner == fuzz::kOwner;
  const bool fresh = known && t.run_id == fuzz::kRunId && played.count(t.episode) &&
                     seen.insert({t.episode, t.agent_id}).second;
  if (fresh) {
    const std::string row = fmt::format("{},{},{},{},{},{},{},{},{}\n", t.episode, t.agent_id, t.step,
                                        csv_number(t.episode_return), csv_number(t.epsilon), csv_number(t.loss),
                                        csv_number(t.mean_q), t.env_steps, t.train_steps);
    if (row.find('\n') != row.size() - 1) __builtin_trap();
  }
  return 0;
}
