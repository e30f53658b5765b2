// ServerCore: what comes in from the agents and railsan-wifi, and what becomes of it.
#include "server_core.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "protocol/codec.h"

namespace railsan::server {
void ServerCore::reject(Rejection r, const std::string& what) {
  std::lock_guard<std::mutex> lock(state_mutex_);
  const std::uint64_t n = rejections_.add(r);
  if (n <= 5 || n % 1000 == 0) spdlog::warn("server: rejected {} ({}; {} so far)", what, name_of(r), n);
}

std::uint64_t ServerCore::rejections(Rejection r) const {
  std::lock_guard<std::mutex> lock(state_mutex_);
  return rejections_[r];
}

std::uint64_t ServerCore::agents_lost() const {
  std::lock_guard<std::mutex> lock(state_mutex_);
  return agents_lost_;
}

std::vector<std::uint32_t> ServerCore::live_agents() const {
  std::lock_guard<std::mutex> lock(state_mutex_);
  return registry_.live_agents();
}

// A sample that an agent's reader refused never took an instance; it is counted with the other
// rejections (telemetry with its own).
void ServerCore::on_guard_drop(const char* topic, bool telemetry, protocol::GuardDrop d, std::uint32_t id) {
  if (telemetry) {
    ++telemetry_refused_;
    return;
  }
  reject(d == protocol::GuardDrop::kNotThisAgent ? Rejection::kWrongPartition : Rejection::kMalformed,
         fmt::format("{} sample naming agent {} in another agent's partition", topic, id));
}

// A hello counts only if it was written in the partition of the agent it names (agent/<id>):
// with DDS-Security only agent k's certificate may write there, so no process joins as another
// robot, and from then on only the participant that joined may act for it.
void ServerCore::on_hello(const Hello& h, const std::vector<std::string>& partitions) {
  if (!protocol::written_in_own_partition(partitions, h.agent_id)) {
    return reject(Rejection::kWrongPartition, fmt::format("hello from agent {} written outside partition {}",
                                                          h.agent_id, protocol::agent_partition(h.agent_id)));
  }
  std::optional<Rejection> refused;
  if (const std::optional<protocol::HelloFault> fault = protocol::hello_error(h, hello_terms_)) {
    refused = rejection_of(*fault);
  }
  bool joined = false;
  const sim::RobotBody body = protocol::hello_body(h, hello_terms_.default_footprint_radius_cells);
  if (!refused) {
    std::lock_guard<std::mutex> lock(state_mutex_);
    const AgentInfo* before = registry_.find(h.agent_id);
    const bool was_alive = before && before->alive && before->owner == h.owner;
    refused = registry_.offer(h, body);
    joined = !refused && !was_alive;
  }
  if (refused) return reject(*refused, fmt::format("hello from agent {}", h.agent_id));
  if (!joined) return;
  if (port_) port_->agent_joined(h.agent_id);  // its results' way out, before its first episode
  spdlog::info("server: agent {} joined (policy {}, footprint radius {}, speed {}); it plays from the next episode",
               h.agent_id, h.policy, body.footprint_radius_cells, body.speed_cells);
}

bool ServerCore::on_action(const ActionSample& a) {
  std::optional<Rejection> refused;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    refused = coordinator_.offer(a, registry_);
    if (!refused) return coordinator_.complete();
  }
  reject(*refused, fmt::format("action from agent {} for episode {} step {}", a.agent_id, a.episode, a.step));
  return false;
}

std::set<std::uint32_t> ServerCore::on_participant_lost(const std::string& owner) {
  std::set<std::uint32_t> fleet;
  std::lock_guard<std::mutex> lock(state_mutex_);
  for (std::uint32_t id : registry_.lose(owner)) {
    spdlog::warn("server: agent {} lost (its participant left or its lease expired); the run goes on without it", id);
    coordinator_.drop(id);
    ++agents_lost_;
  }
  for (const auto& [id, info] : registry_.agents()) fleet.insert(id);
  return fleet;
}

void ServerCore::on_participant_seen(const std::string& owner) {
  std::vector<std::uint32_t> back;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    back = registry_.revive(owner);
  }
  for (std::uint32_t id : back) {
    if (port_) port_->agent_joined(id);
    spdlog::warn("server: agent {} is back (its participant, dropped when its lease expired, was discovered again); "
                 "it plays from the next episode",
                 id);
  }
}

// One row of telemetry.csv per agent and finished episode, from agents of this run only.
void ServerCore::on_telemetry(const protocol::AgentTelemetry& t, const std::string& owner) {
  bool known = false;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    const AgentInfo* info = registry_.find(t.agent_id);
    known = info && info->owner == owner;
  }
  // Only a row from the agent itself, of this run, for an episode played, and the first one for
  // that episode counts (a forged row must not use up the real one's place).
  const bool fresh = known && t.run_id == run_id_ && played_.count(t.episode) &&
                     telemetry_seen_.insert({t.episode, t.agent_id}).second;
  if (!fresh) {
    ++telemetry_rejected_;
    if (telemetry_rejected_ <= 5) {
      spdlog::warn("server: ignored telemetry from agent {} for episode {} (unknown sender, another run, an episode "
                   "not played, or a repeat)", t.agent_id, t.episode);
    }
    return;
  }
  write_telemetry_row(t);
}

void ServerCore::write_telemetry_row(const protocol::AgentTelemetry& t) {
  if (!telemetry_) {
    const auto path = std::filesystem::path(opt_.out) / "telemetry.csv";
    std::error_code ec;
    const bool append = resumed_ && std::filesystem::exists(path, ec);  // a resumed run goes on with its rows
    telemetry_ = std::make_unique<runlog::TelemetryFile>(path, append);
    if (!telemetry_->ok()) spdlog::error("server: cannot write {}/telemetry.csv; telemetry is not recorded", opt_.out);
  }
  telemetry_->add({t.episode, t.agent_id, t.step, t.episode_return, t.epsilon, t.loss, t.mean_q, t.env_steps,
                   t.train_steps});
}

// Keeps the newest observation's clusters as cells. A stale or repeated sample (seq not above the
// last) is ignored; clusters that are not numbers, hold nobody, or fall off the floor are dropped
// and counted.
void ServerCore::on_clusters(const protocol::ClusterObservation& o) {
  std::lock_guard<std::mutex> lock(wifi_mutex_);
  ++wifi_.samples;
  if (o.seq <= wifi_.last_seq) {
    ++wifi_.rejected["stale"];
    return;
  }
  if (o.clusters.size() > protocol::kMaxObservedClusters) {
    ++wifi_.rejected["too_many_clusters"];
    return;
  }
  std::vector<sim::ObservedGroup> cells;
  for (const protocol::ObservedCluster& c : o.clusters) {
    const char* why = nullptr;
    const auto cell = protocol::observed_cluster_cell(*map_, c, &why);
    if (!cell) {
      ++wifi_.rejected[why];
      continue;
    }
    cells.push_back({*cell, c.people});
  }
  wifi_.last_seq = o.seq;
  wifi_.latest = std::move(cells);
  ++wifi_.observations;
}

}  // namespace railsan::server
