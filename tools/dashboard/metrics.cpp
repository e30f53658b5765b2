// /metrics: LiveState in Prometheus's text exposition format 0.0.4. Names follow its conventions:
// the railsan_ prefix, base units in the name (seconds), _total on counters, one label per
// dimension (reason, agent).
#include <cmath>
#include <string>

#include <fmt/format.h>

#include "live_state.h"

namespace railsan::dashboard {
namespace {

// A sample value as Prometheus writes it: NaN, +Inf, -Inf or the shortest round-trip decimal.
std::string value(double v) {
  if (std::isnan(v)) return "NaN";
  if (std::isinf(v)) return v > 0 ? "+Inf" : "-Inf";
  return fmt::format("{}", v);
}

class Exposition {
 public:
  // A metric's HELP and TYPE lines, once, before its samples.
  Exposition& family(const char* name, const char* type, const char* help) {
    out_ += fmt::format("# HELP {} {}\n# TYPE {} {}\n", name, help, name, type);
    return *this;
  }
  Exposition& sample(const std::string& name, double v, const std::string& labels = {}) {
    out_ += labels.empty() ? fmt::format("{} {}\n", name, value(v)) : fmt::format("{}{{{}}} {}\n", name, labels, value(v));
    return *this;
  }
  std::string take() { return std::move(out_); }

 private:
  std::string out_;
};

}  // namespace

std::string LiveState::metrics_text() const {
  std::lock_guard<std::mutex> lock(mutex_);
  Exposition e;
  const bool framed = map_ && frame_;
  const double nan = std::nan("");
  e.family("railsan_episode", "gauge", "Episode of the newest heatmap frame (0 before the first).")
      .sample("railsan_episode", framed ? frame_->episode : 0);
  e.family("railsan_step", "gauge", "Step of the newest heatmap frame (0: before the first move).")
      .sample("railsan_step", framed ? frame_->step : 0);
  e.family("railsan_max_steps", "gauge", "Step limit of the current episode.").sample("railsan_max_steps", max_steps_);
  e.family("railsan_clean_fraction", "gauge", "Share of free cells whose priority is at most the clean threshold.")
      .sample("railsan_clean_fraction", framed ? frame_->clean_fraction : nan);
  e.family("railsan_priority_left", "gauge", "Priority left on the map, summed over the free cells.")
      .sample("railsan_priority_left", framed ? frame_->priority_left : nan);
  e.family("railsan_team_reward", "gauge", "Sum of the robots' rewards in the newest step.")
      .sample("railsan_team_reward", framed ? frame_->team_reward : nan);
  e.family("railsan_episode_reward", "gauge", "Sum of the robots' rewards since the episode started.")
      .sample("railsan_episode_reward", framed ? frame_->total_reward : nan);
  int alive = 0;
  for (const auto& [id, a] : agents_) alive += a.alive ? 1 : 0;
  e.family("railsan_agents_alive", "gauge", "Agents that said hello and whose participant is alive (DDS liveliness).")
      .sample("railsan_agents_alive", alive);
  e.family("railsan_agents_lost_total", "counter", "Agents whose participant left or whose lease expired.")
      .sample("railsan_agents_lost_total", static_cast<double>(agents_lost_));
  e.family("railsan_agent_reward", "gauge", "Reward (Eq. 2) of each robot in its newest step.");
  for (const RobotView& r : robots_) e.sample("railsan_agent_reward", r.reward, fmt::format("agent=\"{}\"", r.agent_id));
  e.family("railsan_agent_episode_return", "gauge", "Each robot's rewards summed since the episode started.");
  for (const RobotView& r : robots_) {
    e.sample("railsan_agent_episode_return", r.episode_return, fmt::format("agent=\"{}\"", r.agent_id));
  }
  // The newest telemetry of each agent (learning runs): exploration rate and loss.
  std::map<std::uint32_t, const protocol::AgentTelemetry*> newest;
  for (const protocol::AgentTelemetry& t : telemetry_) newest[t.agent_id] = &t;
  e.family("railsan_agent_epsilon", "gauge", "Exploration rate of each agent at the end of its last episode (NaN: none).");
  for (const auto& [id, t] : newest) e.sample("railsan_agent_epsilon", t->epsilon, fmt::format("agent=\"{}\"", id));
  e.family("railsan_agent_loss", "gauge", "Huber loss of each agent's last training step (NaN: none).");
  for (const auto& [id, t] : newest) e.sample("railsan_agent_loss", t->loss, fmt::format("agent=\"{}\"", id));
  e.family("railsan_episodes_finished_total", "counter", "Episodes that ended, as the dashboard saw them.")
      .sample("railsan_episodes_finished_total", static_cast<double>(episodes_.size()));
  if (status_) {
    e.family("railsan_server_agents_alive", "gauge", "Agents alive in the server's registry.")
        .sample("railsan_server_agents_alive", status_->agents_alive);
    e.family("railsan_steps_played_total", "counter", "Steps the server played.")
        .sample("railsan_steps_played_total", static_cast<double>(status_->steps_played));
    e.family("railsan_steps_with_missing_actions_total", "counter", "Steps that went without every robot's action.")
        .sample("railsan_steps_with_missing_actions_total", static_cast<double>(status_->steps_with_missing_actions));
    e.family("railsan_rejected_total", "counter", "Samples the server rejected, by reason (docs/dds.md).");
    for (const auto& [reason, n] : status_->rejected) {
      e.sample("railsan_rejected_total", static_cast<double>(n), fmt::format("reason=\"{}\"", reason));
    }
    const protocol::RoundTripHistogram& h = status_->round_trip;
    e.family("railsan_lockstep_round_trip_seconds", "histogram",
             "Lockstep round trip: from a step's frame to the last robot's action.");
    for (std::size_t i = 0; i < h.bounds_s.size(); ++i) {
      e.sample("railsan_lockstep_round_trip_seconds_bucket", static_cast<double>(h.buckets[i]),
               fmt::format("le=\"{}\"", value(h.bounds_s[i])));
    }
    e.sample("railsan_lockstep_round_trip_seconds_bucket", static_cast<double>(h.count), "le=\"+Inf\"");
    e.sample("railsan_lockstep_round_trip_seconds_sum", h.sum_s);
    e.sample("railsan_lockstep_round_trip_seconds_count", static_cast<double>(h.count));
  }
  e.family("railsan_dashboard_refused_total", "counter",
           "Samples the dashboard did not show (another run, before a map, not fitting the map), by topic.");
  for (const auto& [topic, n] : refused_) {
    e.sample("railsan_dashboard_refused_total", static_cast<double>(n), fmt::format("topic=\"{}\"", topic));
  }
  return e.take();
}

}  // namespace railsan::dashboard
