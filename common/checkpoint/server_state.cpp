#include "checkpoint/server_state.h"

#include <bit>
#include <cmath>
#include <variant>

#include <fmt/format.h>

#include "checkpoint/framing.h"
#include "server_state.pb.h"

namespace railsan::checkpoint {
namespace {
namespace fs = std::filesystem;
using framing::get_le;
using framing::put_le;

std::string quoted(const std::string& s) { return fmt::format("\"{}\"", s); }
std::string hex(std::uint64_t v) { return fmt::format("{:#018x}", v); }

pb::EpisodeSnapshot episode_message(const fs::path& file, const sim::EpisodeSnapshot& s) {
  const cv::Mat1f& p = s.priority;
  if (p.size() != s.wake.size()) {
    throw CheckpointError(fmt::format("cannot save the server state {}: the heatmap is {} x {} but the wake {} x {}",
                                      file.string(), p.rows, p.cols, s.wake.rows, s.wake.cols));
  }
  pb::EpisodeSnapshot m;
  m.set_seed(s.seed);
  m.set_step(s.step);
  for (const sim::Cell& c : s.robots) {
    pb::GridCell* g = m.add_robots();
    g->set_row(c.row);
    g->set_col(c.col);
  }
  for (const sim::RobotBody& b : s.bodies) {
    pb::Body* g = m.add_bodies();
    g->set_footprint_radius_cells(b.footprint_radius_cells);
    g->set_speed_cells(b.speed_cells);
  }
  m.set_rows(static_cast<std::uint32_t>(p.rows));
  m.set_cols(static_cast<std::uint32_t>(p.cols));
  std::string priority, wake;
  priority.reserve(p.total() * 4);
  wake.reserve(p.total());
  for (int r = 0; r < p.rows; ++r) {
    for (int c = 0; c < p.cols; ++c) {
      put_le(priority, std::bit_cast<std::uint32_t>(p(r, c)), 4);
      wake.push_back(static_cast<char>(s.wake(r, c)));
    }
  }
  m.set_priority(std::move(priority));
  m.set_wake(std::move(wake));
  pb::CrowdState* crowd = m.mutable_crowd();
  for (std::uint64_t w : s.crowd.rng) crowd->add_rng_state(w);
  for (const sim::Cluster& k : s.crowd.clusters) {
    pb::Cluster* g = crowd->add_clusters();
    g->set_row(k.cell.row);
    g->set_col(k.cell.col);
    g->set_heading(k.heading);
    g->set_rank(k.rank);
    g->set_people(k.people);
  }
  crowd->set_reduction(s.crowd.reduction);
  m.set_done(s.done);
  m.set_reached_goal(s.reached_goal);
  return m;
}

sim::EpisodeSnapshot episode_of(const fs::path& file, const pb::EpisodeSnapshot& m, const sim::StationMap& map) {
  if (m.rows() != static_cast<std::uint32_t>(map.rows()) || m.cols() != static_cast<std::uint32_t>(map.cols())) {
    throw CheckpointError(fmt::format("{}: the saved episode's heatmap is {} x {}, the map {} is {} x {}", file.string(),
                                      m.rows(), m.cols(), map.name, map.rows(), map.cols()));
  }
  const auto cells = static_cast<std::size_t>(map.rows()) * static_cast<std::size_t>(map.cols());
  if (m.priority().size() != cells * 4 || m.wake().size() != cells) {
    throw CheckpointError(fmt::format("{}: the saved heatmap holds {} bytes and the wake {}; {} x {} cells need {} and {}",
                                      file.string(), m.priority().size(), m.wake().size(), map.rows(), map.cols(),
                                      cells * 4, cells));
  }
  if (m.crowd().rng_state_size() != 4) {
    throw CheckpointError(
        fmt::format("{}: the crowd's random state has {} words, not 4", file.string(), m.crowd().rng_state_size()));
  }
  sim::EpisodeSnapshot s;
  s.seed = m.seed();
  s.step = m.step();
  for (const pb::GridCell& g : m.robots()) s.robots.push_back({g.row(), g.col()});
  for (const pb::Body& b : m.bodies()) s.bodies.push_back({b.footprint_radius_cells(), b.speed_cells()});
  s.priority.create(map.rows(), map.cols());
  s.wake.create(map.rows(), map.cols());
  std::size_t i = 0;
  for (int r = 0; r < map.rows(); ++r) {
    for (int c = 0; c < map.cols(); ++c, ++i) {
      s.priority(r, c) = std::bit_cast<float>(static_cast<std::uint32_t>(get_le(m.priority(), 4 * i, 4)));
      s.wake(r, c) = static_cast<unsigned char>(m.wake()[i]);
    }
  }
  for (int w = 0; w < 4; ++w) s.crowd.rng[static_cast<std::size_t>(w)] = m.crowd().rng_state(w);
  for (const pb::Cluster& k : m.crowd().clusters()) s.crowd.clusters.push_back({{k.row(), k.col()}, k.heading(), k.rank(), k.has_people() ? k.people() : 1});
  s.crowd.reduction = m.crowd().reduction();
  s.done = m.done();
  s.reached_goal = m.reached_goal();
  return s;
}

}  // namespace

std::uint64_t config_digest(const sim::SimConfig& config) {
  sim::SimConfig copy = config;  // config_fields points into a config it may change
  std::string bytes;
  for (const sim::ConfigField& f : sim::config_fields(copy)) {
    bytes += f.key;
    bytes += '=';
    if (const auto* d = std::get_if<double*>(&f.value)) put_le(bytes, std::bit_cast<std::uint64_t>(**d), 8);
    if (const auto* i = std::get_if<int*>(&f.value)) put_le(bytes, static_cast<std::uint64_t>(std::int64_t{**i}), 8);
    if (const auto* b = std::get_if<bool*>(&f.value)) put_le(bytes, **b ? 1 : 0, 1);
    bytes += ';';
  }
  return framing::fnv1a(bytes);
}

std::optional<std::string> fingerprint_mismatch(const Fingerprint& saved, const Fingerprint& now) {
  auto differs = [](const char* field, const std::string& was, const std::string& is) {
    return fmt::format("the {} is {} in the saved state, {} now", field, was, is);
  };
  if (saved.map_hash != now.map_hash) return differs("map hash", hex(saved.map_hash), hex(now.map_hash));
  if (saved.run_seed != now.run_seed) {
    return differs("run seed", fmt::format("{}", saved.run_seed), fmt::format("{}", now.run_seed));
  }
  if (saved.config_digest != now.config_digest) {
    return differs("simulation config digest", hex(saved.config_digest), hex(now.config_digest));
  }
  if (saved.episodes != now.episodes) {
    return differs("number of episodes", fmt::format("{}", saved.episodes), fmt::format("{}", now.episodes));
  }
  if (saved.first_episode != now.first_episode) {
    return differs("first episode", fmt::format("{}", saved.first_episode), fmt::format("{}", now.first_episode));
  }
  if (saved.crowd_mode != now.crowd_mode) return differs("crowd mode", quoted(saved.crowd_mode), quoted(now.crowd_mode));
  if (saved.team_size != now.team_size) {
    return differs("team size", fmt::format("{}", saved.team_size), fmt::format("{}", now.team_size));
  }
  return std::nullopt;
}

void save_server_state(const fs::path& file, const ServerState& state) {
  pb::ServerState m;
  m.set_schema_version(kServerStateSchemaVersion);
  pb::Fingerprint* f = m.mutable_fingerprint();
  f->set_map_hash(state.fingerprint.map_hash);
  f->set_run_seed(state.fingerprint.run_seed);
  f->set_config_digest(state.fingerprint.config_digest);
  f->set_episodes(state.fingerprint.episodes);
  f->set_first_episode(state.fingerprint.first_episode);
  f->set_crowd_mode(state.fingerprint.crowd_mode);
  f->set_team_size(state.fingerprint.team_size);
  m.set_next_episode(state.next_episode);
  m.set_in_episode(state.in_episode);
  for (std::uint32_t id : state.team) m.add_team(id);
  if (state.in_episode) *m.mutable_episode() = episode_message(file, state.episode);
  m.set_total_reward(state.total_reward);
  for (double r : state.robot_returns) m.add_robot_returns(r);
  m.set_episodes_done(state.episodes_done);
  m.set_episodes_csv_bytes(state.episodes_csv_bytes);
  m.set_steps_csv_bytes(state.steps_csv_bytes);
  m.set_timeline_csv_bytes(state.timeline_csv_bytes);
  m.set_finished(state.finished);
  for (const auto& [name, value] : state.counters) (*m.mutable_counters())[name] = value;
  framing::write_framed(file, framing::kServerStateFile, kServerStateSchemaVersion, m);
}

ServerState load_server_state(const fs::path& file, const sim::StationMap& map) {
  pb::ServerState m;
  if (!m.ParseFromString(framing::read_framed(file, framing::kServerStateFile, kServerStateSchemaVersion))) {
    throw CheckpointError(fmt::format("{}: the server state payload does not parse", file.string()));
  }
  if (m.schema_version() != kServerStateSchemaVersion) {
    throw CheckpointError(
        fmt::format("{}: payload schema version {} does not match its header", file.string(), m.schema_version()));
  }
  if (m.in_episode() && !m.has_episode()) {
    throw CheckpointError(fmt::format("{}: the state is in an episode but holds none", file.string()));
  }
  if (!m.in_episode() && m.has_episode()) {
    throw CheckpointError(fmt::format("{}: the state holds an episode but is not in one", file.string()));
  }
  ServerState s;
  const pb::Fingerprint& f = m.fingerprint();
  s.fingerprint = {f.map_hash(), f.run_seed(), f.config_digest(), f.episodes(), f.first_episode(), f.crowd_mode(),
                   f.team_size()};
  s.next_episode = m.next_episode();
  s.in_episode = m.in_episode();
  s.team.assign(m.team().begin(), m.team().end());
  if (s.in_episode) s.episode = episode_of(file, m.episode(), map);
  s.total_reward = m.total_reward();
  if (!std::isfinite(s.total_reward)) {
    throw CheckpointError(fmt::format("{}: the episode's total reward is {}", file.string(), s.total_reward));
  }
  s.robot_returns.assign(m.robot_returns().begin(), m.robot_returns().end());
  if (!s.robot_returns.empty() && s.robot_returns.size() != s.team.size()) {
    throw CheckpointError(fmt::format("{}: {} robots' returns for a team of {}", file.string(), s.robot_returns.size(),
                                      s.team.size()));
  }
  for (double r : s.robot_returns) {
    if (!std::isfinite(r)) throw CheckpointError(fmt::format("{}: a robot's return is {}", file.string(), r));
  }
  s.episodes_done = m.episodes_done();
  s.episodes_csv_bytes = m.episodes_csv_bytes();
  s.steps_csv_bytes = m.steps_csv_bytes();
  s.timeline_csv_bytes = m.timeline_csv_bytes();
  s.finished = m.finished();
  for (const auto& [name, value] : m.counters()) s.counters[name] = value;
  return s;
}

}  // namespace railsan::checkpoint
