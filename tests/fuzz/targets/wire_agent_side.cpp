// The samples an agent reads from the network, deserialized by their generated PubSubTypes: the
// first byte picks the type (0 station_map, 1 heatmap, 2 episode_control, 3 agent_result, modulo
// 4), the rest is the sample's bytes. Each is mapped by protocol::from_msg, and goes through the
// checks the agent applies (the station map's size, mask and hash in from_msg, a frame's size and
// robots, a team member's body); the decoders throw protocol::DecodeError on bad data.
#include "protocol/wire.h"
#include "wire_support.h"

using namespace railsan;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::uint8_t* bytes = data + 1;
  const std::size_t n = size - 1;
  try {
    switch (data[0] % 4) {
      case 0: {
        msg::StationMap m;
        if (!fuzz::deserialize<msg::StationMapPubSubType>(bytes, n, m)) return 0;
        const protocol::StationMapSample map = protocol::from_msg(m);  // DecodeError unless it all holds
        if (!map.map || map.map->rows() != static_cast<int>(m.rows()) || protocol::map_hash(*map.map) != m.map_hash()) {
          __builtin_trap();
        }
        break;
      }
      case 1: {
        msg::HeatmapFrame m;
        if (!fuzz::deserialize<msg::HeatmapFramePubSubType>(bytes, n, m)) return 0;
        const protocol::HeatmapFrame f = protocol::from_msg(std::move(m));
        const cv::Mat1f p = protocol::dequantize_priority(f.priority_q, static_cast<int>(f.rows), static_cast<int>(f.cols));
        if (p.rows != static_cast<int>(f.rows)) __builtin_trap();
        // The agent's checks against its map (a 6 x 8 station) and a team of two.
        static const sim::StationMap station{cv::Mat1b(6, 8, std::uint8_t{1}), 1.0, 0.0, 0.0, 0.0, "fuzz"};
        if (!protocol::frame_size_error(f, station)) (void)protocol::frame_robots_error(f, station, 2);
        break;
      }
      case 2: {
        msg::EpisodeControl m;
        if (!fuzz::deserialize<msg::EpisodeControlPubSubType>(bytes, n, m)) return 0;
        const protocol::EpisodeControl c = protocol::from_msg(m);
        for (const protocol::TeamMember& t : c.team) {
          if (!protocol::member_error(t) && !sim::valid_body(t.body)) __builtin_trap();
        }
        break;
      }
      default: {
        msg::AgentResult m;
        if (!fuzz::deserialize<msg::AgentResultPubSubType>(bytes, n, m)) return 0;
        (void)protocol::from_msg(m);
        break;
      }
    }
  } catch (const protocol::DecodeError&) {
  }
  return 0;
}
