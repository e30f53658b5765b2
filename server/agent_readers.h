#pragma once
// The server's readers of what agents write: for each agent k, its own hello, action and telemetry
// readers in its partition agent/<k>, each guarded to take agent k's id only and to hold one
// instance (dds/agent_guard.h). One reader of every agent's samples held an instance per agent id
// and never freed it, so a single participant writing hundreds of ids silenced the whole fleet
// (issue 16); now a writer can fill at most the one-instance readers of the partitions it writes
// in, and a robot's certificate, which may write only in its own partition, reaches only its own.
//
// A set is opened when discovery shows a writer in agent/<k> (the agent's writers are announced
// before its first sample, and hellos are transient-local: the reader catches up). Opening is
// bounded: kMaxPartitionsPerParticipant per participant, kMaxAgentSets in all; a set is closed
// when every participant writing there has left, unless its agent belongs to the fleet.
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>

#include "dds/node.h"

namespace railsan::server {

class AgentReaders {
 public:
  // Within the server's permissions (agent/*), but no agent's partition (protocol::agent_of_partition).
  static constexpr const char* kDiscoveryPartition = "agent/discovery";
  static constexpr std::size_t kMaxPartitionsPerParticipant = 16;
  static constexpr std::size_t kMaxAgentSets = 512;

  enum class Refusal { kParticipantLimit, kSetLimit };
  struct Callbacks {
    dds::Reader<dds::topics::AgentHello>::Callback hello;
    dds::Reader<dds::topics::AgentAction>::Callback action;
    dds::Reader<dds::topics::AgentTelemetry>::Callback telemetry;
    // A sample refused by a guard (a Fast DDS thread): its topic, why, the id it named.
    std::function<void(const char* topic, dds::GuardDrop, std::uint32_t)> on_drop;
  };
  AgentReaders(dds::Node& node, Callbacks callbacks);

  // Main thread: discovery announced a writer. Opens the sets of the agent partitions it writes
  // in, within the bounds; returns a refusal for a partition beyond them.
  std::optional<Refusal> writer_seen(const dds::Node::DiscoveredWriter& writer);
  // Main thread: a participant left. Closes the sets nobody writes in any more, except those for
  // which `keep(agent_id)` holds (agents of the fleet keep theirs, and come back to them).
  void participant_lost(const std::string& owner, const std::function<bool(std::uint32_t)>& keep);

  std::size_t open_sets() const { return sets_.size(); }
  bool is_open(std::uint32_t agent_id) const { return sets_.count(agent_id) > 0; }
  // Everything the readers of one topic saw, over every set opened so far (closed ones included).
  dds::ReaderCounts counts(const std::string& topic) const;

 private:
  struct Set {
    std::unique_ptr<dds::Reader<dds::topics::AgentHello>> hello;
    std::unique_ptr<dds::Reader<dds::topics::AgentAction>> action;
    std::unique_ptr<dds::Reader<dds::topics::AgentTelemetry>> telemetry;
    std::set<std::string> writers_from;  // participants with a writer in the partition
  };
  void open(std::uint32_t agent_id);
  void close(std::map<std::uint32_t, Set>::iterator it);

  dds::Node& node_;
  Callbacks callbacks_;
  // One reader per agent topic in kDiscoveryPartition, where no agent writes: a Discovery Server
  // tells a client only of the writers of topics it reads, so without these the server would never
  // hear of an agent's writers and never open its readers. They admit no sample (their guard's id
  // is no agent's) and hold no instance.
  std::unique_ptr<dds::Reader<dds::topics::AgentHello>> hello_presence_;
  std::unique_ptr<dds::Reader<dds::topics::AgentAction>> action_presence_;
  std::unique_ptr<dds::Reader<dds::topics::AgentTelemetry>> telemetry_presence_;
  std::map<std::uint32_t, Set> sets_;
  std::map<std::string, std::set<std::uint32_t>> partitions_of_;  // participant -> agent partitions it writes in
  std::map<std::string, dds::ReaderCounts> closed_counts_;         // topic -> counts of closed sets
};

}  // namespace railsan::server
