#pragma once
// Every railsan topic declared once: its name, its generated type (and the PubSubType registered
// for it) and its QoS (docs/dds.md explains the choices). dds::Writer and dds::Reader take a trait,
// so that a writer of one topic cannot be handed another topic's message.
#include "dds/checked_type.h"
#include "railsanPubSubTypes.h"

namespace railsan::dds {

// The QoS of one topic.
struct TopicQos {
  bool reliable = true;
  bool transient_local = false;
  int writer_depth = 1;  // KEEP_LAST, per instance on keyed topics: what a late joiner catches up on
  int reader_depth = 1;  // KEEP_LAST at the reader: samples of one key arriving together are all kept
};

namespace topics {

// Checked: a sample that Fast CDR refuses is dropped instead of aborting the process (checked_type.h).
template <class Message, class PubSub>
struct Topic {
  using Type = Message;
  using PubSubType = Checked<PubSub>;
};

// Everything is RELIABLE: lockstep needs every frame, result and action. TRANSIENT_LOCAL where a
// late joiner must catch up without asking: the map, episode control, hellos, the last clusters.
// Frames, results and actions are TRANSIENT_LOCAL with a small depth too: a reader matched a moment
// after a sample was written (discovery is per endpoint) still gets the latest one.
struct StationMap : Topic<msg::StationMap, msg::StationMapPubSubType> {
  static constexpr const char* kName = "railsan/station_map";
  static constexpr TopicQos kQos{true, true, 1, 1};
};
struct Heatmap : Topic<msg::HeatmapFrame, msg::HeatmapFramePubSubType> {
  static constexpr const char* kName = "railsan/heatmap";
  static constexpr TopicQos kQos{true, true, 2, 2};
};
struct AgentResult : Topic<msg::AgentResult, msg::AgentResultPubSubType> {
  static constexpr const char* kName = "railsan/agent_result";
  static constexpr TopicQos kQos{true, true, 1, 16};
};
struct AgentAction : Topic<msg::AgentAction, msg::AgentActionPubSubType> {
  static constexpr const char* kName = "railsan/agent_action";
  static constexpr TopicQos kQos{true, true, 1, 16};
};
struct EpisodeControl : Topic<msg::EpisodeControl, msg::EpisodeControlPubSubType> {
  static constexpr const char* kName = "railsan/episode_control";
  static constexpr TopicQos kQos{true, true, 8, 16};
};
struct AgentHello : Topic<msg::AgentHello, msg::AgentHelloPubSubType> {
  static constexpr const char* kName = "railsan/agent_hello";
  static constexpr TopicQos kQos{true, true, 1, 16};
};
struct AgentTelemetry : Topic<msg::AgentTelemetry, msg::AgentTelemetryPubSubType> {
  static constexpr const char* kName = "railsan/agent_telemetry";
  static constexpr TopicQos kQos{true, false, 16, 64};
};
struct Clusters : Topic<msg::ClusterObservation, msg::ClusterObservationPubSubType> {
  static constexpr const char* kName = "railsan/clusters";
  static constexpr TopicQos kQos{true, true, 1, 4};
};
// The server's counters for observers: a dashboard started late gets the newest at once.
struct ServerStatus : Topic<msg::ServerStatus, msg::ServerStatusPubSubType> {
  static constexpr const char* kName = "railsan/server_status";
  static constexpr TopicQos kQos{true, true, 1, 1};
};
// A stream: a late reader needs no old positions.
struct People : Topic<msg::PeopleObservation, msg::PeopleObservationPubSubType> {
  static constexpr const char* kName = "railsan/people";
  static constexpr TopicQos kQos{true, false, 4, 8};
};

}  // namespace topics

}  // namespace railsan::dds
