#include "protocol/messages.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "protocol/codec.h"
#include "wifi/wifi.h"

namespace railsan::protocol {

std::optional<std::uint32_t> agent_id_of(const std::uint8_t* data, std::size_t length) {
  if (!data || length < 8) return std::nullopt;
  // Encapsulation (RTPS 10.5): 0x0000 CDR big-endian, 0x0001 CDR little-endian; options follow.
  if (data[0] != 0 || data[1] > 1) return std::nullopt;
  const bool little = data[1] == 1;
  std::uint32_t id = 0;
  for (int i = 0; i < 4; ++i) id = (id << 8) | data[4 + (little ? 3 - i : i)];
  return id;
}

const char* name_of(GuardDrop d) {
  switch (d) {
    case GuardDrop::kMalformed: return "malformed";
    case GuardDrop::kNotThisAgent: return "not_this_agent";
    case GuardDrop::kCount: break;
  }
  return "?";
}

std::optional<GuardDrop> admit(const std::uint8_t* data, std::size_t length, std::uint32_t agent_id) {
  const std::optional<std::uint32_t> id = agent_id_of(data, length);
  if (!id) return GuardDrop::kMalformed;
  if (*id != agent_id) return GuardDrop::kNotThisAgent;
  return std::nullopt;
}

std::string agent_partition(std::uint32_t agent_id) { return "agent/" + std::to_string(agent_id); }

std::optional<std::uint32_t> agent_of_partition(std::string_view partition) {
  constexpr std::string_view kPrefix = "agent/";
  if (partition.substr(0, kPrefix.size()) != kPrefix) return std::nullopt;
  const std::string_view digits = partition.substr(kPrefix.size());
  if (digits.empty() || digits.size() > 10 || (digits.size() > 1 && digits[0] == '0')) return std::nullopt;
  std::uint64_t k = 0;
  for (char c : digits) {
    if (c < '0' || c > '9') return std::nullopt;
    k = k * 10 + static_cast<std::uint64_t>(c - '0');
  }
  if (k > 0xffffffffULL) return std::nullopt;
  return static_cast<std::uint32_t>(k);
}

bool written_in_own_partition(const std::vector<std::string>& partitions, std::uint32_t agent_id) {
  return std::find(partitions.begin(), partitions.end(), agent_partition(agent_id)) != partitions.end();
}

std::optional<std::string> frame_size_error(const HeatmapFrame& f, const sim::StationMap& map) {
  if (f.rows == static_cast<std::uint32_t>(map.rows()) && f.cols == static_cast<std::uint32_t>(map.cols()) &&
      f.priority_q.size() == map.free.total()) {
    return std::nullopt;
  }
  return fmt::format("a heatmap of {} x {} with {} values (the map is {} x {})", f.rows, f.cols, f.priority_q.size(),
                     map.rows(), map.cols());
}

std::optional<std::string> frame_robots_error(const HeatmapFrame& f, const sim::StationMap& map, std::size_t team_size) {
  const bool on_map = std::all_of(f.robots.begin(), f.robots.end(), [&](const sim::Cell& c) { return map.in_bounds(c); });
  if (f.robots.size() == team_size && on_map) return std::nullopt;
  return fmt::format("a heatmap whose {} robot cells do not match the team of {} on the map", f.robots.size(), team_size);
}

std::optional<std::string> member_error(const TeamMember& m) {
  if (sim::valid_body(m.body)) return std::nullopt;
  return fmt::format("a body of footprint {}, speed {}", m.body.footprint_radius_cells, m.body.speed_cells);
}

sim::RobotBody hello_body(const AgentHello& h, int default_footprint_radius_cells) {
  return {h.footprint_radius_cells == -1 ? default_footprint_radius_cells : h.footprint_radius_cells, h.speed_cells};
}

std::optional<HelloFault> hello_error(const AgentHello& h, const HelloTerms& terms) {
  if (h.protocol != terms.protocol) return HelloFault::kWrongProtocol;
  if (h.run_id != terms.run_id) return HelloFault::kWrongRun;
  if (h.map_rows != terms.map_rows || h.map_cols != terms.map_cols || h.map_hash != terms.map_hash) {
    return HelloFault::kWrongMap;
  }
  if (!valid_name(h.policy)) return HelloFault::kBadText;
  if (!sim::valid_body(hello_body(h, terms.default_footprint_radius_cells))) return HelloFault::kBadBody;
  return std::nullopt;
}

std::optional<sim::Cell> observed_cluster_cell(const sim::StationMap& map, const ObservedCluster& c, const char** why) {
  if (!std::isfinite(c.x_m) || !std::isfinite(c.y_m) || !std::isfinite(c.radius_m) || c.people == 0) {
    *why = "bad_cluster";
    return std::nullopt;
  }
  const auto cell = wifi::map_point_to_cell(map, {c.x_m, c.y_m});
  if (!cell || !map.is_free(*cell)) {
    *why = "off_the_floor";
    return std::nullopt;
  }
  return cell;
}

}  // namespace railsan::protocol
