#include "agent_core.h"

#include <algorithm>
#include <exception>
#include <utility>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "protocol/codec.h"
#include "sim/episode.h"
#include "sim/seeds.h"

namespace railsan::agent {

std::string_view name_of(AgentState state) {
  switch (state) {
    case AgentState::WaitingForMap: return "waiting-for-map";
    case AgentState::Ready: return "ready";
    case AgentState::Playing: return "playing";
    case AgentState::Rejoining: return "rejoining";
    case AgentState::Finished: return "finished";
    case AgentState::Stopped: return "stopped";
    case AgentState::Failed: return "failed";
  }
  return "unknown";
}

AgentCore::AgentCore(AgentIdentity identity, PolicyFactory make_policy, Clock::time_point joined_at)
    : identity_(std::move(identity)), make_policy_(std::move(make_policy)), joined_at_(joined_at) {}

// Samples count only while the robot is in the domain and the run is not over for it.
bool AgentCore::accepting() const { return !over() && state_ != AgentState::Rejoining; }

// A policy that throws, or a checkpoint that cannot be read: this robot cannot do what it was asked.
template <class F>
Outputs AgentCore::guarded(F&& handle) {
  Outputs out;
  if (!accepting()) return out;
  try {
    handle(out);
  } catch (const std::exception& err) {
    fail(err.what());
  }
  return out;
}

void AgentCore::fail(std::string why) {
  if (state_ == AgentState::Failed) return;
  state_ = AgentState::Failed;
  failure_ = std::move(why);
}

int AgentCore::exit_status() const {
  switch (state_) {
    case AgentState::Finished: return 0;
    case AgentState::Stopped: return 130;
    case AgentState::Failed: return 1;
    default: return -1;
  }
}

std::string AgentCore::status_line() const {
  if (!map_) return "waiting for the server";
  if (state_ == AgentState::Playing) return fmt::format("run {:08x} episode {}", run_id_, episode_);
  return fmt::format("run {:08x} between episodes", run_id_);
}

Outputs AgentCore::on_map(const std::string& writer, const std::optional<protocol::StationMapSample>& announcement) {
  return guarded([&](Outputs& out) {
    if (!writer.empty()) server_ = writer;
    if (!announcement) return;
    map_ = announcement->map;
    run_id_ = announcement->run_id;
    state_ = AgentState::Ready;
    server_lost_at_.reset();
    out.emplace_back(protocol::AgentHello{identity_.id, protocol::kProtocolVersion, identity_.incarnation,
                                          identity_.policy, run_id_, static_cast<std::uint32_t>(map_->rows()),
                                          static_cast<std::uint32_t>(map_->cols()), announcement->map_hash,
                                          identity_.footprint_radius_cells, identity_.speed_cells});
    spdlog::info("agent {}: got station '{}' ({} x {}) of run {:08x}; said hello", identity_.id,
                 protocol::printable(map_->name), map_->rows(), map_->cols(), run_id_);
  });
}

Outputs AgentCore::on_control(const protocol::EpisodeControl& c) {
  return guarded([&](Outputs& out) {
    if (!map_ || c.run_id != run_id_) return;
    switch (c.event) {
      case protocol::EpisodeEvent::kRunEnd:
        spdlog::info("agent {}: the server ended the run", identity_.id);
        out.emplace_back(SaveCheckpoint{true, episodes_played_});
        state_ = AgentState::Finished;
        return;
      case protocol::EpisodeEvent::kEnd:
        if (state_ == AgentState::Playing && c.episode == episode_) state_ = AgentState::Ready;
        return;
      case protocol::EpisodeEvent::kUnknown:
        // Decoded from a value outside the enum (a hostile or newer writer): not a start.
        spdlog::warn("agent {}: ignored an episode control of unknown event {}", identity_.id, c.event_value);
        return;
      case protocol::EpisodeEvent::kStart: break;
    }
    const auto me = std::find_if(c.team.begin(), c.team.end(),
                                 [&](const protocol::TeamMember& m) { return m.agent_id == identity_.id; });
    if (me == c.team.end()) return;
    if (state_ == AgentState::Playing && c.episode == episode_) return;  // a repeat (transient-local catch-up)
    if (const std::optional<std::string> why = protocol::member_error(*me)) {
      spdlog::warn("agent {}: ignored an episode start with {}", identity_.id, *why);
      return;
    }
    start_episode(c, *me, out);
  });
}

void AgentCore::start_episode(const protocol::EpisodeControl& c, const protocol::TeamMember& me, Outputs& out) {
  episode_ = c.episode;
  state_ = AgentState::Playing;
  position_ = me.start;
  robot_index_ = static_cast<int>(me.robot_index);
  team_size_ = c.team.size();
  known_step_ = 0;
  acted_step_.reset();
  if (policy_.policy && policy_.fixed_footprint && me.body.footprint_radius_cells != footprint_radius_) {
    return fail(fmt::format("the server gave this robot a footprint radius of {} after {}",
                            me.body.footprint_radius_cells, footprint_radius_));
  }
  footprint_radius_ = me.body.footprint_radius_cells;
  speed_ = me.body.speed_cells;
  if (!policy_.policy) policy_ = make_policy_(PolicyRequest{map_, footprint_radius_, c.seed});
  episode_return_ = 0.0;
  policy_.policy->reset(sim::agent_seed(c.seed, robot_index_));
  frame_.reset();
  spdlog::debug("agent {}: episode {} starts at ({}, {})", identity_.id, episode_, position_.row, position_.col);
  if (early_frame_ && early_frame_->run_id == run_id_ && early_frame_->episode == episode_) {
    protocol::HeatmapFrame f = std::move(*early_frame_);
    early_frame_.reset();
    if (frame_fits(f)) {
      frame_ = std::move(f);
      maybe_act(out);
    }
  }
}

// The frame's shape against the map and the team (protocol's checks); counts and logs what does
// not fit. A final frame (done) needs no robots.
bool AgentCore::frame_fits(const protocol::HeatmapFrame& f) {
  std::optional<std::string> why = protocol::frame_size_error(f, *map_);
  if (!why && f.done) {
    state_ = AgentState::Ready;
    return false;
  }
  if (!why) why = protocol::frame_robots_error(f, *map_, team_size_);
  if (!why) return true;
  ++broken_frames_;
  spdlog::warn("agent {}: ignored {}", identity_.id, *why);
  return false;
}

Outputs AgentCore::on_frame(protocol::HeatmapFrame&& f) {
  return guarded([&](Outputs& out) {
    if (map_ && f.run_id == run_id_ && f.episode > episode_) {
      // The first frame of an episode whose start has not arrived yet: the topics are repaired
      // independently, so under packet loss the frame can overtake its episode start. Kept (the
      // newest only) for that start; the server sends it once, and waits for this robot's action.
      early_frame_ = std::move(f);
      return;
    }
    if (state_ != AgentState::Playing || f.run_id != run_id_ || f.episode != episode_) return;
    if (!frame_fits(f)) return;
    frame_ = std::move(f);
    maybe_act(out);
  });
}

Outputs AgentCore::on_result(const protocol::AgentResult& r) {
  return guarded([&](Outputs& out) {
    if (state_ != AgentState::Playing || r.run_id != run_id_ || r.episode != episode_) return;
    if (r.step <= known_step_ && known_step_ != 0) return;  // a repeat, or overtaken by a newer one
    position_ = r.position;
    known_step_ = r.step;
    episode_return_ += r.reward;
    if (r.acted) policy_.policy->feedback(r.reward, r.done);
    if (r.done) {
      state_ = AgentState::Ready;
      end_episode(r.step, out);
      return;
    }
    maybe_act(out);
  });
}

void AgentCore::end_episode(std::uint32_t last_step, Outputs& out) {
  ++episodes_played_;
  protocol::AgentTelemetry done;
  done.agent_id = identity_.id;
  done.run_id = run_id_;
  done.episode = episode_;
  done.step = last_step;
  done.episode_return = episode_return_;
  out.emplace_back(done);
  if (identity_.checkpoint_every > 0 && episodes_played_ % static_cast<std::uint64_t>(identity_.checkpoint_every) == 0) {
    out.emplace_back(SaveCheckpoint{false, episodes_played_});
  }
}

// Acts once per step, when both the frame and this robot's position for that step are known.
void AgentCore::maybe_act(Outputs& out) {
  if (!frame_ || frame_->step != known_step_ || (acted_step_ && *acted_step_ == known_step_)) return;
  const cv::Mat1f priority =
      protocol::dequantize_priority(frame_->priority_q, static_cast<int>(frame_->rows), static_cast<int>(frame_->cols));
  team_.clear();
  if (robot_index_ >= 0 && static_cast<std::size_t>(robot_index_) < frame_->robots.size()) {
    team_.assign(frame_->robots.begin(), frame_->robots.end());
  }
  const sim::Action a = policy_.policy->act(
      {priority, *map_, position_, footprint_radius_, static_cast<int>(known_step_), robot_index_, team_, speed_});
  out.emplace_back(protocol::AgentAction{identity_.id, run_id_, episode_, known_step_, static_cast<int>(a)});
  acted_step_ = known_step_;
}

void AgentCore::on_participant_lost(const std::string& participant, Clock::time_point now) {
  if (!accepting() || participant != server_) return;
  spdlog::warn("agent {}: the server left; waiting for a server to publish a map", identity_.id);
  server_lost_at_ = now;
}

Outputs AgentCore::tick(Clock::time_point now) {
  Outputs out;
  if (!accepting()) return out;
  std::string why;
  if (server_lost_at_ && now - *server_lost_at_ > kReconnectAfter) {
    why = fmt::format("no server for {} s", kReconnectAfter.count());
  } else if (identity_.secured && !map_ && now - joined_at_ > kSecureRejoinAfter) {
    // With DDS-Security, Fast DDS 2.9 sometimes leaves an authentication handshake stalled (seen:
    // 1 of 8 agents never matched the server in a minute); a new participant handshakes afresh.
    why = fmt::format("no station map {} s after joining the secured domain", kSecureRejoinAfter.count());
  } else {
    return out;
  }
  state_ = AgentState::Rejoining;
  server_lost_at_.reset();
  map_.reset();
  out.emplace_back(Rejoin{std::move(why)});
  return out;
}

void AgentCore::rejoined(Clock::time_point now) {
  if (state_ != AgentState::Rejoining) return;
  state_ = AgentState::WaitingForMap;
  joined_at_ = now;
}

Outputs AgentCore::stop() {
  Outputs out;
  if (over()) return out;
  state_ = AgentState::Stopped;
  out.emplace_back(SaveCheckpoint{true, episodes_played_});  // interrupted: keep what was learnt
  return out;
}

}  // namespace railsan::agent
