#include "protocol/wire.h"

#include <fmt/format.h>

namespace railsan::protocol {

msg::StationMap to_msg(const sim::StationMap& map, std::uint32_t run_id) {
  msg::StationMap m;
  m.protocol(kProtocolVersion);
  m.run_id(run_id);
  m.name(map.name);
  m.rows(static_cast<std::uint32_t>(map.rows()));
  m.cols(static_cast<std::uint32_t>(map.cols()));
  m.resolution_m(map.resolution_m);
  m.origin_x_m(map.origin_x_m);
  m.origin_y_m(map.origin_y_m);
  m.origin_yaw_rad(map.origin_yaw_rad);
  m.free_bits(pack_free_mask(map.free));
  m.map_hash(map_hash(map));
  return m;
}

StationMapSample from_msg(const msg::StationMap& m) {
  if (m.protocol() != kProtocolVersion) {
    throw DecodeError(fmt::format("a map of protocol {} (this side speaks {})", m.protocol(), kProtocolVersion));
  }
  if (m.rows() == 0 || m.cols() == 0 || m.rows() > sim::kMaxMapSide || m.cols() > sim::kMaxMapSide) {
    throw DecodeError(fmt::format("map size {} x {} is outside 1..{}", m.rows(), m.cols(), sim::kMaxMapSide));
  }
  auto map = std::make_shared<sim::StationMap>();
  map->free = unpack_free_mask(m.free_bits(), static_cast<int>(m.rows()), static_cast<int>(m.cols()));
  map->resolution_m = m.resolution_m();
  map->origin_x_m = m.origin_x_m();
  map->origin_y_m = m.origin_y_m();
  map->origin_yaw_rad = m.origin_yaw_rad();
  map->name = m.name();
  if (map_hash(*map) != m.map_hash()) throw DecodeError("map hash does not match its mask");
  return {m.protocol(), m.run_id(), m.map_hash(), std::move(map)};
}

msg::HeatmapFrame to_msg(HeatmapFrame f) {
  msg::HeatmapFrame m;
  m.run_id(f.run_id);
  m.episode(f.episode);
  m.step(f.step);
  m.rows(f.rows);
  m.cols(f.cols);
  m.priority_q(std::move(f.priority_q));
  m.clean_fraction(f.clean_fraction);
  m.priority_left(f.priority_left);
  m.team_reward(f.team_reward);
  m.total_reward(f.total_reward);
  m.done(f.done);
  m.reached_goal(f.reached_goal);
  m.robots().reserve(f.robots.size());
  for (const sim::Cell& c : f.robots) {
    msg::RobotCell rc;
    rc.row(c.row);
    rc.col(c.col);
    m.robots().push_back(rc);
  }
  return m;
}

HeatmapFrame from_msg(msg::HeatmapFrame&& m) {
  HeatmapFrame f;
  f.run_id = m.run_id();
  f.episode = m.episode();
  f.step = m.step();
  f.rows = m.rows();
  f.cols = m.cols();
  f.priority_q = std::move(m.priority_q());
  f.clean_fraction = m.clean_fraction();
  f.priority_left = m.priority_left();
  f.team_reward = m.team_reward();
  f.total_reward = m.total_reward();
  f.done = m.done();
  f.reached_goal = m.reached_goal();
  f.robots.reserve(m.robots().size());
  for (const msg::RobotCell& c : m.robots()) f.robots.push_back({c.row(), c.col()});
  return f;
}

msg::AgentResult to_msg(const AgentResult& r) {
  msg::AgentResult m;
  m.agent_id(r.agent_id);
  m.run_id(r.run_id);
  m.episode(r.episode);
  m.step(r.step);
  m.row(r.position.row);
  m.col(r.position.col);
  m.moved(r.moved);
  m.acted(r.acted);
  m.cleaned_row(r.cleaned.y);
  m.cleaned_col(r.cleaned.x);
  m.cleaned_rows(r.cleaned.height);
  m.cleaned_cols(r.cleaned.width);
  m.cp(r.cp);
  m.reward(r.reward);
  m.done(r.done);
  m.episode_return(r.episode_return);
  return m;
}

AgentResult from_msg(const msg::AgentResult& m) {
  return {m.agent_id(),
          m.run_id(),
          m.episode(),
          m.step(),
          {m.row(), m.col()},
          m.moved(),
          m.acted(),
          cv::Rect(m.cleaned_col(), m.cleaned_row(), m.cleaned_cols(), m.cleaned_rows()),
          m.cp(),
          m.reward(),
          m.done(),
          m.episode_return()};
}

msg::AgentAction to_msg(const AgentAction& a) {
  msg::AgentAction m;
  m.agent_id(a.agent_id);
  m.run_id(a.run_id);
  m.episode(a.episode);
  m.step(a.step);
  m.action(static_cast<std::uint8_t>(a.action));
  return m;
}

AgentAction from_msg(const msg::AgentAction& m) {
  return {m.agent_id(), m.run_id(), m.episode(), m.step(), static_cast<int>(m.action())};
}

namespace {
msg::EpisodeEvent event_to_msg(EpisodeEvent e) {
  switch (e) {
    case EpisodeEvent::kStart: return msg::EPISODE_START;
    case EpisodeEvent::kEnd: return msg::EPISODE_END;
    case EpisodeEvent::kRunEnd: return msg::RUN_END;
    case EpisodeEvent::kUnknown: break;
  }
  throw std::invalid_argument("an episode control of unknown event cannot be written");
}

EpisodeEvent event_from_msg(msg::EpisodeEvent e) {
  switch (e) {
    case msg::EPISODE_START: return EpisodeEvent::kStart;
    case msg::EPISODE_END: return EpisodeEvent::kEnd;
    case msg::RUN_END: return EpisodeEvent::kRunEnd;
  }
  return EpisodeEvent::kUnknown;
}
}  // namespace

msg::EpisodeControl to_msg(const EpisodeControl& c) {
  msg::EpisodeControl m;
  m.run_id(c.run_id);
  m.event(event_to_msg(c.event));
  m.episode(c.episode);
  m.seed(c.seed);
  m.max_steps(c.max_steps);
  m.footprint_radius_cells(c.footprint_radius_cells);
  for (const TeamMember& t : c.team) {
    msg::TeamMember tm;
    tm.agent_id(t.agent_id);
    tm.robot_index(t.robot_index);
    tm.row(t.start.row);
    tm.col(t.start.col);
    tm.footprint_radius_cells(t.body.footprint_radius_cells);
    tm.speed_cells(t.body.speed_cells);
    m.team().push_back(tm);
  }
  m.steps(c.steps);
  m.reached_goal(c.reached_goal);
  m.clean_fraction(c.clean_fraction);
  m.priority_left(c.priority_left);
  m.total_reward(c.total_reward);
  return m;
}

EpisodeControl from_msg(const msg::EpisodeControl& m) {
  EpisodeControl c;
  c.run_id = m.run_id();
  c.event = event_from_msg(m.event());
  c.event_value = static_cast<int>(m.event());
  c.episode = m.episode();
  c.seed = m.seed();
  c.max_steps = m.max_steps();
  c.footprint_radius_cells = m.footprint_radius_cells();
  c.team.reserve(m.team().size());
  for (const msg::TeamMember& t : m.team()) {
    c.team.push_back({t.agent_id(), t.robot_index(), {t.row(), t.col()}, {t.footprint_radius_cells(), t.speed_cells()}});
  }
  c.steps = m.steps();
  c.reached_goal = m.reached_goal();
  c.clean_fraction = m.clean_fraction();
  c.priority_left = m.priority_left();
  c.total_reward = m.total_reward();
  return c;
}

msg::AgentHello to_msg(const AgentHello& h) {
  msg::AgentHello m;
  m.agent_id(h.agent_id);
  m.protocol(h.protocol);
  m.incarnation(h.incarnation);
  m.policy(h.policy);
  m.run_id(h.run_id);
  m.map_rows(h.map_rows);
  m.map_cols(h.map_cols);
  m.map_hash(h.map_hash);
  m.footprint_radius_cells(h.footprint_radius_cells);
  m.speed_cells(h.speed_cells);
  return m;
}

AgentHello from_msg(const msg::AgentHello& m) {
  return {m.agent_id(), m.protocol(), m.incarnation(), m.policy(), m.run_id(), m.map_rows(), m.map_cols(),
          m.map_hash(), m.footprint_radius_cells(), m.speed_cells()};
}

msg::AgentTelemetry to_msg(const AgentTelemetry& t) {
  msg::AgentTelemetry m;
  m.agent_id(t.agent_id);
  m.run_id(t.run_id);
  m.episode(t.episode);
  m.step(t.step);
  m.loss(t.loss);
  m.epsilon(t.epsilon);
  m.episode_return(t.episode_return);
  m.mean_q(t.mean_q);
  m.env_steps(t.env_steps);
  m.train_steps(t.train_steps);
  return m;
}

AgentTelemetry from_msg(const msg::AgentTelemetry& m) {
  return {m.agent_id(), m.run_id(), m.episode(), m.step(), m.loss(), m.epsilon(), m.episode_return(), m.mean_q(),
          m.env_steps(), m.train_steps()};
}

msg::ClusterObservation to_msg(const ClusterObservation& o) {
  msg::ClusterObservation m;
  m.seq(o.seq);
  m.time_s(o.time_s);
  m.source(o.source);
  m.clusters().reserve(o.clusters.size());
  for (const ObservedCluster& c : o.clusters) {
    msg::ObservedCluster mc;
    mc.x_m(c.x_m);
    mc.y_m(c.y_m);
    mc.radius_m(c.radius_m);
    mc.people(c.people);
    m.clusters().push_back(mc);
  }
  return m;
}

ClusterObservation from_msg(const msg::ClusterObservation& m) {
  ClusterObservation o{m.seq(), m.time_s(), m.source(), {}};
  o.clusters.reserve(m.clusters().size());
  for (const msg::ObservedCluster& c : m.clusters()) o.clusters.push_back({c.x_m(), c.y_m(), c.radius_m(), c.people()});
  return o;
}

msg::PeopleObservation to_msg(const PeopleObservation& o) {
  msg::PeopleObservation m;
  m.seq(o.seq);
  m.time_s(o.time_s);
  m.people().reserve(o.people.size());
  for (const PersonPosition& p : o.people) {
    msg::PersonPosition mp;
    mp.anon_id(p.anon_id);
    mp.x_m(p.x_m);
    mp.y_m(p.y_m);
    mp.accuracy_m(p.accuracy_m);
    m.people().push_back(mp);
  }
  return m;
}

PeopleObservation from_msg(const msg::PeopleObservation& m) {
  PeopleObservation o{m.seq(), m.time_s(), {}};
  o.people.reserve(m.people().size());
  for (const msg::PersonPosition& p : m.people()) o.people.push_back({p.anon_id(), p.x_m(), p.y_m(), p.accuracy_m()});
  return o;
}

msg::ServerStatus to_msg(const ServerStatus& s) {
  msg::ServerStatus m;
  m.run_id(s.run_id);
  m.episode(s.episode);
  m.step(s.step);
  m.agents_alive(s.agents_alive);
  m.agents_lost(s.agents_lost);
  m.steps_played(s.steps_played);
  m.steps_with_missing_actions(s.steps_with_missing_actions);
  for (const auto& [reason, count] : s.rejected) {
    msg::RejectionCount c;
    c.reason(reason);
    c.count(count);
    m.rejected().push_back(std::move(c));
  }
  m.round_trip_le_s(s.round_trip.bounds_s);
  m.round_trip_buckets(std::vector<uint64_t>(s.round_trip.buckets.begin(), s.round_trip.buckets.end()));
  m.round_trip_count(s.round_trip.count);
  m.round_trip_sum_s(s.round_trip.sum_s);
  return m;
}

ServerStatus from_msg(const msg::ServerStatus& m) {
  ServerStatus s;
  s.run_id = m.run_id();
  s.episode = m.episode();
  s.step = m.step();
  s.agents_alive = m.agents_alive();
  s.agents_lost = m.agents_lost();
  s.steps_played = m.steps_played();
  s.steps_with_missing_actions = m.steps_with_missing_actions();
  for (const msg::RejectionCount& c : m.rejected()) s.rejected.emplace_back(c.reason(), c.count());
  s.round_trip.bounds_s = m.round_trip_le_s();
  s.round_trip.buckets.assign(m.round_trip_buckets().begin(), m.round_trip_buckets().end());
  s.round_trip.count = m.round_trip_count();
  s.round_trip.sum_s = m.round_trip_sum_s();
  return s;
}

}  // namespace railsan::protocol
