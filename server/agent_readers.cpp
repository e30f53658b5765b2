#include "agent_readers.h"

namespace railsan::server {
namespace topics = dds::topics;

namespace {
bool agent_topic(const std::string& topic) {
  return topic == topics::AgentHello::kName || topic == topics::AgentAction::kName ||
         topic == topics::AgentTelemetry::kName;
}
}  // namespace

AgentReaders::AgentReaders(dds::Node& node, Callbacks callbacks) : node_(node), callbacks_(std::move(callbacks)) {
  constexpr std::uint32_t kNoAgent = 0xffffffffu;
  auto none = [] { return dds::Guarded{kNoAgent, {}}; };
  hello_presence_ = node_.reader<topics::AgentHello>([](msg::AgentHello&&, const auto&) {}, kDiscoveryPartition, none());
  action_presence_ = node_.reader<topics::AgentAction>([](msg::AgentAction&&, const auto&) {}, kDiscoveryPartition, none());
  telemetry_presence_ =
      node_.reader<topics::AgentTelemetry>([](msg::AgentTelemetry&&, const auto&) {}, kDiscoveryPartition, none());
}

std::optional<AgentReaders::Refusal> AgentReaders::writer_seen(const dds::Node::DiscoveredWriter& writer) {
  if (!agent_topic(writer.topic)) return std::nullopt;
  std::optional<Refusal> refused;
  for (const std::string& p : writer.partitions) {
    const std::optional<std::uint32_t> k = protocol::agent_of_partition(p);
    if (!k) continue;
    std::set<std::uint32_t>& mine = partitions_of_[writer.owner];
    if (!mine.count(*k) && mine.size() >= kMaxPartitionsPerParticipant) {
      refused = Refusal::kParticipantLimit;
      continue;
    }
    auto it = sets_.find(*k);
    if (it == sets_.end()) {
      if (sets_.size() >= kMaxAgentSets) {
        refused = Refusal::kSetLimit;
        continue;
      }
      open(*k);
      it = sets_.find(*k);
    }
    mine.insert(*k);
    it->second.writers_from.insert(writer.owner);
  }
  return refused;
}

void AgentReaders::participant_lost(const std::string& owner, const std::function<bool(std::uint32_t)>& keep) {
  auto mine = partitions_of_.find(owner);
  if (mine == partitions_of_.end()) return;
  for (std::uint32_t k : mine->second) {
    auto it = sets_.find(k);
    if (it == sets_.end()) continue;
    it->second.writers_from.erase(owner);
    if (it->second.writers_from.empty() && !keep(k)) close(it);
  }
  partitions_of_.erase(mine);
}

void AgentReaders::open(std::uint32_t k) {
  const std::string partition = dds::agent_partition(k);
  auto guard = [this, k](const char* topic) {
    return dds::Guarded{k, [this, topic](dds::GuardDrop d, std::uint32_t named) { callbacks_.on_drop(topic, d, named); }};
  };
  Set s;
  s.hello = node_.reader<topics::AgentHello>(callbacks_.hello, partition, guard(topics::AgentHello::kName));
  s.action = node_.reader<topics::AgentAction>(callbacks_.action, partition, guard(topics::AgentAction::kName));
  s.telemetry = node_.reader<topics::AgentTelemetry>(callbacks_.telemetry, partition, guard(topics::AgentTelemetry::kName));
  sets_.emplace(k, std::move(s));
}

void AgentReaders::close(std::map<std::uint32_t, Set>::iterator it) {
  closed_counts_[topics::AgentHello::kName] += it->second.hello->counts();
  closed_counts_[topics::AgentAction::kName] += it->second.action->counts();
  closed_counts_[topics::AgentTelemetry::kName] += it->second.telemetry->counts();
  sets_.erase(it);
}

dds::ReaderCounts AgentReaders::counts(const std::string& topic) const {
  dds::ReaderCounts c;
  if (auto it = closed_counts_.find(topic); it != closed_counts_.end()) c = it->second;
  for (const auto& [k, s] : sets_) {
    if (topic == topics::AgentHello::kName) c += s.hello->counts();
    if (topic == topics::AgentAction::kName) c += s.action->counts();
    if (topic == topics::AgentTelemetry::kName) c += s.telemetry->counts();
  }
  return c;
}

}  // namespace railsan::server
