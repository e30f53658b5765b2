#pragma once
// Admission of agent-keyed samples before Fast DDS gives them an instance (issue 16).
//
// A keyed reader holds one instance per agent id, and an instance lives as long as a writer of it
// does: one participant writing hundreds of distinct ids filled the server's readers of every
// agent, after which Fast DDS dropped every real robot's sample. So each agent's samples are read
// by readers of their own, in the agent's partition agent/<k> (server/agent_readers.h), and each
// such reader is guarded: a content filter that Fast DDS evaluates on its receive thread before a
// sample reaches the reader's history, which admits agent k's id only. A refused sample never
// takes an instance; the reader holds one at most. Every decision is counted, and every refusal
// by reason.
//
// (A content filter sees the sample's payload, not its writer: Fast DDS 2.9 leaves the writer's
// GUID out of the filter's FilterSampleInfo for received samples, measured. Hence the id rule.)
#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>

#include <fastdds/dds/topic/IContentFilter.hpp>

#include "protocol/messages.h"

namespace railsan::dds {

// The decision itself is the wire's (protocol/messages.h: admit); the guard runs it on Fast DDS's
// receive thread and counts it.
using protocol::GuardDrop;
using protocol::kGuardDropKinds;
using protocol::name_of;

// What one reader saw: how often its guard decided (a sample the reader could not take yet is sent
// again and decided again, so this counts deliveries, not distinct samples), what the guard
// refused, what the reader's owner took, and what Fast DDS reported lost or rejected in between.
struct ReaderCounts {
  std::uint64_t evaluated = 0;
  std::array<std::uint64_t, kGuardDropKinds> dropped{};
  std::uint64_t taken = 0;
  std::uint64_t lost = 0;      // SAMPLE_LOST: never received (e.g. gone from the writer's history)
  std::uint64_t rejected = 0;  // SAMPLE_REJECTED: refused by the reader's resource limits
  std::uint64_t dropped_total() const;
  ReaderCounts& operator+=(const ReaderCounts& other);
};

// The content filter of one agent's reader (Node::guarded_topic registers it).
class AgentGuard : public eprosima::fastdds::dds::IContentFilter {
 public:
  using OnDrop = std::function<void(GuardDrop, std::uint32_t named_id)>;
  AgentGuard(std::uint32_t agent_id, OnDrop on_drop) : agent_id_(agent_id), on_drop_(std::move(on_drop)) {}

  bool evaluate(const SerializedPayload& payload, const FilterSampleInfo& info, const GUID_t& reader) const override;
  std::uint64_t evaluated() const { return evaluated_.load(); }
  std::array<std::uint64_t, kGuardDropKinds> dropped() const;

 private:
  std::uint32_t agent_id_;
  OnDrop on_drop_;
  mutable std::atomic<std::uint64_t> evaluated_{0};
  mutable std::array<std::atomic<std::uint64_t>, kGuardDropKinds> dropped_{};
};

}  // namespace railsan::dds
