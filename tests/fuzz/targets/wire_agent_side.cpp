// The samples an agent reads from the network, deserialized by their generated PubSubTypes: the
// first byte picks the type (0 station_map, 1 heatmap, 2 episode_control, 3 agent_result, modulo
// 4), the rest is the sample's bytes. The station map and heatmap then go through the decoders the
// agent applies (protocol::unpack_free_mask with the agent's size limit and map hash check,
// protocol::dequantize_priority), which throw protocol::DecodeError on bad data.
#include "protocol/codec.h"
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
        if (m.rows() < 1 || m.cols() < 1 || m.rows() > static_cast<std::uint32_t>(sim::kMaxMapSide) ||
            m.cols() > static_cast<std::uint32_t>(sim::kMaxMapSide)) {
          return 0;  // the agent refuses it (DecodeError) before decoding
        }
        sim::StationMap map;
        map.free = protocol::unpack_free_mask(m.free_bits(), static_cast<int>(m.rows()), static_cast<int>(m.cols()));
        map.resolution_m = m.resolution_m();
        (void)(protocol::map_hash(map) == m.map_hash());
        break;
      }
      case 1: {
        msg::HeatmapFrame f;
        if (!fuzz::deserialize<msg::HeatmapFramePubSubType>(bytes, n, f)) return 0;
        const cv::Mat1f p = protocol::dequantize_priority(f.priority_q(), static_cast<int>(f.rows()), static_cast<int>(f.cols()));
        if (p.rows != static_cast<int>(f.rows())) __builtin_trap();
        break;
      }
      case 2: {
        msg::EpisodeControl c;
        if (!fuzz::deserialize<msg::EpisodeControlPubSubType>(bytes, n, c)) return 0;
        break;
      }
      default: {
        msg::AgentResult r;
        if (!fuzz::deserialize<msg::AgentResultPubSubType>(bytes, n, r)) return 0;
        break;
      }
    }
  } catch (const protocol::DecodeError&) {
  }
  return 0;
}
