// The DDS types as railsan registers them (dds::Checked around the generated PubSubTypes): a
// sample that Fast CDR refuses must deserialize to "false" (Fast DDS then drops it), never throw:
// an exception from deserialize() goes through Fast DDS into its receive thread and aborts the
// process. Inputs from tests/fuzz (wire_* targets, corpus files bad-encapsulation).
#include <cstdint>
#include <string>

#include <fastcdr/exceptions/Exception.h>
#include <fastdds/rtps/common/SerializedPayload.h>
#include <gtest/gtest.h>

#include "dds/checked_type.h"
#include "railsan.h"
#include "railsanPubSubTypes.h"

namespace railsan::dds {
namespace {
using eprosima::fastrtps::rtps::SerializedPayload_t;

template <class PubSubType, class Sample>
std::string serialize(Sample& sample) {
  PubSubType type;
  SerializedPayload_t payload(type.getSerializedSizeProvider(&sample)());
  EXPECT_TRUE(type.serialize(&sample, &payload));
  return std::string(reinterpret_cast<const char*>(payload.data), payload.length);
}

template <class Type, class Sample>
bool deserialize(Type& type, const std::string& bytes, Sample& out) {
  SerializedPayload_t payload(static_cast<std::uint32_t>(bytes.size()));
  std::copy(bytes.begin(), bytes.end(), reinterpret_cast<char*>(payload.data));
  payload.length = static_cast<std::uint32_t>(bytes.size());
  return type.deserialize(&payload, &out);
}

msg::AgentAction action() {
  msg::AgentAction a;
  a.agent_id(3);
  a.run_id(0x5eed1234u);
  a.episode(2);
  a.step(17);
  a.action(5);
  return a;
}

TEST(CheckedTypes, AValidSampleDeserializes) {
  msg::AgentAction a = action();
  const std::string bytes = serialize<msg::AgentActionPubSubType>(a);
  Checked<msg::AgentActionPubSubType> type;
  msg::AgentAction out;
  ASSERT_TRUE(deserialize(type, bytes, out));
  EXPECT_EQ(out, a);
}

TEST(CheckedTypes, ABadEncapsulationHeaderIsDroppedNotThrown) {
  msg::AgentAction a = action();
  std::string bytes = serialize<msg::AgentActionPubSubType>(a);
  for (const auto& [at, value] : {std::pair{0, '\x84'}, std::pair{1, '\x07'}}) {  // non-zero first byte; unknown kind
    std::string bad = bytes;
    bad[static_cast<std::size_t>(at)] = value;
    msg::AgentAction out;
    msg::AgentActionPubSubType generated;  // what fastddsgen makes: it throws (the bug)
    EXPECT_THROW(deserialize(generated, bad, out), eprosima::fastcdr::exception::Exception);
    Checked<msg::AgentActionPubSubType> checked;  // what railsan registers
    EXPECT_FALSE(deserialize(checked, bad, out));
  }
}

TEST(CheckedTypes, ABooleanThatIsNeitherZeroNorOneIsDropped) {
  msg::HeatmapFrame f;
  f.run_id(1);
  f.done(false);
  const std::string off = serialize<msg::HeatmapFramePubSubType>(f);
  f.done(true);
  std::string bad = serialize<msg::HeatmapFramePubSubType>(f);
  ASSERT_EQ(off.size(), bad.size());
  std::size_t at = 0;
  while (at < bad.size() && bad[at] == off[at]) ++at;
  ASSERT_LT(at, bad.size());  // the byte of `done`
  bad[at] = 2;
  msg::HeatmapFrame out;
  Checked<msg::HeatmapFramePubSubType> checked;
  EXPECT_FALSE(deserialize(checked, bad, out));
}

TEST(CheckedTypes, ATruncatedSampleIsDropped) {
  msg::AgentHello h;
  h.policy("greedy");
  const std::string bytes = serialize<msg::AgentHelloPubSubType>(h);
  Checked<msg::AgentHelloPubSubType> checked;
  for (std::size_t n : {std::size_t{0}, std::size_t{3}, bytes.size() / 2, bytes.size() - 1}) {
    msg::AgentHello out;
    EXPECT_FALSE(deserialize(checked, bytes.substr(0, n), out)) << n << " bytes";
  }
}

}  // namespace
}  // namespace railsan::dds
