#pragma once
// The mapping of every DDS message both ways: the types fastddsgen generates from
// idl/railsan.idl on one side, protocol/messages.h on the other. from_msg of the station map
// decodes and checks it (DecodeError); the other checks of incoming samples are in messages.h.
#include "protocol/codec.h"
#include "protocol/messages.h"
#include "protocol/server_status.h"
#include "railsan.h"

namespace railsan::protocol {

// The server's map as it publishes it (its protocol version, this run, the map hash).
msg::StationMap to_msg(const sim::StationMap& map, std::uint32_t run_id);
// Throws DecodeError for another protocol version, a size outside 1..sim::kMaxMapSide, a mask
// that does not hold the map, or a hash that does not match it.
StationMapSample from_msg(const msg::StationMap& m);

msg::HeatmapFrame to_msg(HeatmapFrame f);
HeatmapFrame from_msg(msg::HeatmapFrame&& f);

msg::AgentResult to_msg(const AgentResult& r);
AgentResult from_msg(const msg::AgentResult& r);

msg::AgentAction to_msg(const AgentAction& a);
AgentAction from_msg(const msg::AgentAction& a);

msg::EpisodeControl to_msg(const EpisodeControl& c);
EpisodeControl from_msg(const msg::EpisodeControl& c);

msg::AgentHello to_msg(const AgentHello& h);
AgentHello from_msg(const msg::AgentHello& h);

msg::AgentTelemetry to_msg(const AgentTelemetry& t);
AgentTelemetry from_msg(const msg::AgentTelemetry& t);

msg::ClusterObservation to_msg(const ClusterObservation& o);
ClusterObservation from_msg(const msg::ClusterObservation& o);

msg::PeopleObservation to_msg(const PeopleObservation& o);
PeopleObservation from_msg(const msg::PeopleObservation& o);

msg::ServerStatus to_msg(const ServerStatus& s);
// Not checked: protocol::status_error says whether an observer may show it.
ServerStatus from_msg(const msg::ServerStatus& s);

}  // namespace railsan::protocol
