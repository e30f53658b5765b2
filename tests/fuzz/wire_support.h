#pragma once
// The wire targets: the bytes are one DDS sample's serialized payload as it arrives from the
// network (a 4-byte encapsulation header, then CDR), deserialized as Fast DDS does when a reader
// takes a sample, by the type railsan registers (common/dds/node.cpp): the PubSubType that
// fastddsgen generates from idl/railsan.idl, wrapped in dds::Checked. A payload that does not
// deserialize is dropped by Fast DDS (deserialize() returns false); an exception out of
// deserialize() goes through Fast DDS into its receive thread and aborts the process.
#include <cstring>

#include <fastdds/rtps/common/SerializedPayload.h>

#include "dds/checked_type.h"
#include "fuzz_support.h"
#include "railsan.h"
#include "railsanPubSubTypes.h"

namespace railsan::fuzz {

template <class PubSubType, class Sample>
bool deserialize(const std::uint8_t* data, std::size_t size, Sample& sample) {
  static dds::Checked<PubSubType> type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(size));
  if (size > 0) std::memcpy(payload.data, data, size);
  payload.length = static_cast<std::uint32_t>(size);
  return type.deserialize(&payload, &sample);
}

// Serializes a sample as a writer would put it on the wire (make_seeds.cpp).
template <class PubSubType, class Sample>
std::string serialize(Sample& sample) {
  PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&sample)());
  if (!type.serialize(&sample, &payload)) throw std::runtime_error("cannot serialize a seed sample");
  return std::string(reinterpret_cast<const char*>(payload.data), payload.length);
}

// The server's run as the wire targets and their seeds see it: its run id, the Termini map's
// size and hash, one registered agent.
inline constexpr std::uint32_t kRunId = 0x5eed1234u;
inline constexpr std::uint32_t kAgentId = 3;
inline constexpr std::uint32_t kEpisode = 2;
inline constexpr std::uint32_t kStep = 17;
inline const std::string kOwner = "participant-of-agent-3";

}  // namespace railsan::fuzz
