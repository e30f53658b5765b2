// ServerCore: the end of the run (the last telemetry, RUN_END, summary.json).
#include "server_core.h"

#include <algorithm>

#include <spdlog/spdlog.h>

namespace railsan::server {
namespace {
double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(p * static_cast<double>(v.size() - 1) + 0.5);
  return v[std::min(i, v.size() - 1)];
}
}  // namespace

// Waits (up to 2 s) for the last episode's telemetry from every agent still alive that played it.
void ServerCore::collect_last_telemetry() {
  if (last_team_.empty()) return;
  pump_until(Clock::now() + std::chrono::seconds(2), [&] {
    std::lock_guard<std::mutex> lock(state_mutex_);
    for (std::uint32_t id : last_team_) {
      const AgentInfo* info = registry_.find(id);
      if (info && info->alive && !telemetry_seen_.count({last_episode_, id})) return false;
    }
    return true;
  });
}

// Lockstep: a run whose steps went without actions (robots standing still while they live) is a
// failure, not a result: it is reported and the server exits with kStatusMissingActions.
bool ServerCore::fleet_did_not_play() const {
  if (opt_.mode != Mode::lockstep || steps_played_ == 0) return false;
  return static_cast<double>(steps_with_missing_actions_) > opt_.max_missing_fraction * static_cast<double>(steps_played_);
}

// The rejections, losses, telemetry and WiFi counts of summary.json.
nlohmann::json ServerCore::counters_json() {
  nlohmann::json out;
  nlohmann::json rejected = nlohmann::json::object();
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    for (int k = 0; k < kRejectionKinds; ++k) rejected[name_of(static_cast<Rejection>(k))] = rejections_[static_cast<Rejection>(k)];
    out["agents_lost"] = agents_lost_;
  }
  out["rejected"] = rejected;
  out["first_episode"] = opt_.first_episode;
  out["resumes"] = counters_.count("resumes") ? counters_.at("resumes") : 0;
  out["telemetry_rows"] = telemetry_seen_.size();
  out["telemetry_rejected"] = telemetry_rejected_ + telemetry_refused_;
  out["crowd"] = std::string(to_string(opt_.crowd));
  if (opt_.crowd == CrowdKind::wifi) {
    std::lock_guard<std::mutex> lock(wifi_mutex_);
    out["wifi"] = {{"samples", wifi_.samples},
                   {"observations", wifi_.observations},
                   {"last_seq", wifi_.last_seq},
                   {"updates_folded", wifi_.updates_folded},
                   {"clusters_folded", wifi_.clusters_folded},
                   {"rejected", wifi_.rejected}};
  }
  out["steps_with_missing_actions"] = steps_with_missing_actions_;
  out["steps_played"] = steps_played_;
  return out;
}

void ServerCore::finish(const runner::RunResult& result) {
  if (!stop_) collect_last_telemetry();
  publish_status(status_episode_, status_step_, true);
  publish_control(protocol::EpisodeEvent::kRunEnd, static_cast<int>(result.episodes.size()), nullptr, {});
  runner::RunOptions o;
  o.map = map_;
  o.map_path = opt_.map_path;
  o.config = config_;
  o.robots = result.episodes.empty() ? 0 : result.episodes.front().robots;
  o.policy = policy_label_;
  o.episodes = opt_.episodes;
  o.seed = opt_.seed;
  nlohmann::json summary = runner::summarize(o, result);
  summary["runtime"] = "dds";
  summary["mode"] = std::string(to_string(opt_.mode));
  summary["domain"] = opt_.domain;
  summary.update(counters_json());
  summary["dds"] = port_->transport_counts();
  summary["lockstep_round_trip_us"] = {{"p50", percentile(round_trip_us_, 0.5)},
                                       {"p90", percentile(round_trip_us_, 0.9)},
                                       {"p99", percentile(round_trip_us_, 0.99)},
                                       {"n", round_trip_us_.size()}};
  folder_->write_summary(summary);
  port_->flush_writes(2000);  // the agents hear RUN_END, observers the last frames, before the participant goes away
  std::uint64_t rejected_total = 0;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    rejected_total = rejections_.total();
  }
  spdlog::info("server: {} episode(s) written to {}; {} message(s) rejected", result.episodes.size(), opt_.out,
               rejected_total);
}

}  // namespace railsan::server
