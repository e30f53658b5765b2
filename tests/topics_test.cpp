// Topics bound to types (common/dds/topics.h): each trait's name and QoS as docs/dds.md's table
// gives them, and a writer or reader that takes its own topic's message only.
#include <type_traits>

#include <gtest/gtest.h>

#include "dds/node.h"

namespace railsan::dds {
namespace {

template <class W, class M>
concept Writes = requires(W w, M m) { w.write(m); };

// A writer of one topic does not compile with another topic's message.
static_assert(Writes<Writer<topics::AgentAction>, msg::AgentAction>);
static_assert(!Writes<Writer<topics::AgentAction>, msg::HeatmapFrame>);
static_assert(!Writes<Writer<topics::Heatmap>, msg::AgentAction>);
static_assert(!Writes<Writer<topics::AgentHello>, msg::AgentTelemetry>);
static_assert(std::is_same_v<Reader<topics::Clusters>::Message, msg::ClusterObservation>);
static_assert(std::is_same_v<Reader<topics::AgentResult>::Message, msg::AgentResult>);

void expect_qos(const TopicQos& q, bool transient_local, int writer_depth, int reader_depth) {
  EXPECT_TRUE(q.reliable);
  EXPECT_EQ(q.transient_local, transient_local);
  EXPECT_EQ(q.writer_depth, writer_depth);
  EXPECT_EQ(q.reader_depth, reader_depth);
}

TEST(Topics, NamesAndQosAreDocsDdsTable) {
  EXPECT_STREQ(topics::StationMap::kName, "railsan/station_map");
  expect_qos(topics::StationMap::kQos, true, 1, 1);
  EXPECT_STREQ(topics::EpisodeControl::kName, "railsan/episode_control");
  expect_qos(topics::EpisodeControl::kQos, true, 8, 16);
  EXPECT_STREQ(topics::Heatmap::kName, "railsan/heatmap");
  expect_qos(topics::Heatmap::kQos, true, 2, 2);
  EXPECT_STREQ(topics::AgentResult::kName, "railsan/agent_result");
  expect_qos(topics::AgentResult::kQos, true, 1, 16);
  EXPECT_STREQ(topics::AgentAction::kName, "railsan/agent_action");
  expect_qos(topics::AgentAction::kQos, true, 1, 16);
  EXPECT_STREQ(topics::AgentHello::kName, "railsan/agent_hello");
  expect_qos(topics::AgentHello::kQos, true, 1, 16);
  EXPECT_STREQ(topics::AgentTelemetry::kName, "railsan/agent_telemetry");
  expect_qos(topics::AgentTelemetry::kQos, false, 16, 64);
  EXPECT_STREQ(topics::Clusters::kName, "railsan/clusters");
  expect_qos(topics::Clusters::kQos, true, 1, 4);
  EXPECT_STREQ(topics::People::kName, "railsan/people");
  expect_qos(topics::People::kQos, false, 4, 8);
  EXPECT_STREQ(topics::ServerStatus::kName, "railsan/server_status");
  expect_qos(topics::ServerStatus::kQos, true, 1, 1);
}

}  // namespace
}  // namespace railsan::dds
