// ServerCore: the run, its episodes and their steps (lockstep: every robot's action or the
// timeout; realtime: a fixed tick), and what each step publishes.
#include "server_core.h"

#include <algorithm>
#include <cstdio>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include "protocol/codec.h"
#include "sim/seeds.h"

namespace railsan::server {

// One episode being played: its number, team and state.
struct ServerCore::EpisodePlay {
  int e;
  std::vector<std::uint32_t> team;
  sim::Episode episode;
};

int ServerCore::run(ServerPort& port) {
  port_ = &port;
  runner::RunResult result;
  int first = opt_.first_episode;
  if (resumed_) {
    result.episodes = finished_rows();
    if (resumed_->finished) {
      spdlog::info("server: the run in {} is complete ({} episodes); nothing to resume", opt_.out, result.episodes.size());
      finish(result);
      return 0;
    }
    first = resumed_->next_episode;
    ++counters_["resumes"];
    spdlog::info("server: resuming the run in {} at episode {}{} ({} episode(s) done before)", opt_.out, first,
                 resumed_->in_episode ? fmt::format(" step {}", resumed_->episode.step) : std::string(),
                 result.episodes.size());
  }
  // A state from the start, so that a server that fails before its first episode (no agents
  // came) and is restarted with --resume goes on with this folder instead of refusing it.
  if (!resumed_) persist_between(first, false);
  port_->publish_map(*map_, run_id_);
  spdlog::info("server: run {:08x}, station '{}' {} x {}, domain {}, {} mode, waiting for {} agent(s)", run_id_,
               map_->name, map_->rows(), map_->cols(), opt_.domain, to_string(opt_.mode), opt_.min_agents);
  const int status = play_run(result, first);
  const int last = opt_.first_episode + opt_.episodes - 1;
  result.interrupted = static_cast<bool>(stop_);
  if (!result.interrupted && status == 0) persist_between(last + 1, true);
  finish(result);
  if (result.interrupted) return 130;
  if (status == 0 && fleet_did_not_play()) {
    spdlog::error("server: {} of {} steps went without an action from every robot of the team (more than {:g}%): the "
                  "fleet did not play; the rejected and dds counts of {}/summary.json say what was dropped",
                  steps_with_missing_actions_, steps_played_, 100.0 * opt_.max_missing_fraction, opt_.out);
    return kStatusMissingActions;
  }
  return status;
}

// The episodes from `first` on, each once its team is there; 1 when the agents did not come.
int ServerCore::play_run(runner::RunResult& result, int first) {
  const int last = opt_.first_episode + opt_.episodes - 1;
  for (int e = first; e <= last && !stop_; ++e) {
    // The first episode waits for the whole team; later ones need at least one agent (if any). A
    // resumed episode waits for its own team (up to the join timeout; who is missing stays put).
    const auto team_size = static_cast<std::size_t>(opt_.min_agents);
    const bool resuming = resumed_ && resumed_->in_episode && e == first;
    const std::size_t needed = e == opt_.first_episode || resuming ? team_size : std::min<std::size_t>(team_size, 1);
    if (resuming) {
      wait_for_team(resumed_->team);
    } else if (!wait_for_agents(needed)) {
      if (stop_) break;
      spdlog::error("server: only {} of {} agent(s) joined within {} s", live_agents().size(), needed, opt_.join_timeout_s);
      return 1;
    }
    if (e == first && opt_.crowd == CrowdKind::wifi) wait_for_wifi();
    auto row = play_episode(e, resuming ? &*resumed_ : nullptr);
    if (!row) break;  // interrupted
    result.episodes.push_back(*row);
  }
  return 0;
}

sim::Episode ServerCore::start_episode(int e, const checkpoint::ServerState* from, const std::vector<std::uint32_t>& team) {
  std::vector<sim::RobotBody> bodies;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    for (auto id : team) bodies.push_back(registry_.find(id) ? registry_.find(id)->body : sim::RobotBody{});
  }
  sim::Episode episode = from ? restore_episode(from->episode)
                              : sim::Episode(map_, config_, std::move(bodies), sim::episode_seed(opt_.seed, e));
  if (from) {
    recorder_.resume(e, from->total_reward, from->robot_returns, episode.robot_count());
    spdlog::info("server: episode {}/{} resumes at step {} with agents [{}], seed {}", e, opt_.episodes,
                 episode.steps_taken(), fmt::join(team, ","), episode.seed());
  } else {
    fold_observed(episode);  // step 0: the crowd as last seen
    recorder_.begin(e, episode);
    spdlog::info("server: episode {}/{} starts with agents [{}], seed {}", e, opt_.episodes, fmt::join(team, ","),
                 episode.seed());
  }
  return episode;
}

// Plays episode e, or goes on with it from a persisted state.
std::optional<runlog::EpisodeRow> ServerCore::play_episode(int e, const checkpoint::ServerState* from) {
  std::vector<std::uint32_t> team = from ? from->team : live_agents();
  EpisodePlay play{e, team, start_episode(e, from, team)};
  persist(e, team, play.episode);
  played_.insert(static_cast<std::uint32_t>(e));
  last_team_ = team;
  last_episode_ = static_cast<std::uint32_t>(e);
  publish_control(protocol::EpisodeEvent::kStart, e, &play.episode, team);
  // The step opens before its frame goes out, so that no answer can arrive before it.
  open_step(play);
  publish_frame(e, play.episode, 0.0);
  while (!play.episode.done()) {
    if (!play_step(play)) return std::nullopt;
  }
  const sim::Episode& episode = play.episode;
  const std::string label = policy_label(team);
  runlog::EpisodeRow row = recorder_.finish(episode, label);
  ++episodes_done_;
  persist_between(e + 1, false);
  publish_control(protocol::EpisodeEvent::kEnd, e, &episode, team);
  policy_label_ = label;
  spdlog::info("server: episode {} ended after {} steps, {:.1f}% clean{}", e, episode.steps_taken(),
               100.0 * episode.metrics().clean_fraction, episode.reached_goal() ? " (goal reached)" : "");
  return row;
}

void ServerCore::open_step(const EpisodePlay& play) {
  std::lock_guard<std::mutex> lock(state_mutex_);
  coordinator_.begin(run_id_, static_cast<std::uint32_t>(play.e), static_cast<std::uint32_t>(play.episode.steps_taken()),
                     play.team);
  for (auto id : play.team) {
    const AgentInfo* info = registry_.find(id);
    if (!info || !info->alive) coordinator_.drop(id);
  }
}

// One step: collects the actions (until all are in, the timeout or the tick), moves the robots,
// publishes the results and the next frame. False when the run was interrupted (the state before
// this step is persisted: a restart goes on from there).
bool ServerCore::play_step(EpisodePlay& play) {
  sim::Episode& episode = play.episode;
  const bool lockstep = opt_.mode == Mode::lockstep;
  const auto complete = [&] {
    std::lock_guard<std::mutex> lock(state_mutex_);
    return coordinator_.complete();
  };
  status_ = fmt::format("run {:08x} episode {} step {}", run_id_, play.e, episode.steps_taken());
  heartbeat_.beat(status_);
  const auto opened = Clock::now();
  const auto deadline = opened + std::chrono::milliseconds(lockstep ? opt_.action_timeout_ms : opt_.tick_ms);
  const bool all_in = lockstep ? pump_until(deadline, complete) : (pump_until(deadline, [] { return false; }), complete());
  std::vector<std::optional<sim::Action>> actions;
  std::vector<std::uint32_t> missing;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    coordinator_.close();
    actions = coordinator_.actions();
    missing = coordinator_.waiting_for();
  }
  if (stop_) {
    persist(play.e, play.team, episode);
    return false;
  }
  count_step(play, all_in, opened, missing);
  sim::StepOutcome out = episode.step(actions);
  if (opt_.crowd == CrowdKind::wifi && out.step % config_.crowd.update_period_steps == 0) {
    // The WiFi update period, as for the simulated moving crowd (case study 2).
    fold_observed(episode);
    out.metrics = episode.metrics();
    out.done = episode.done();
    out.reached_goal = episode.reached_goal();
  }
  const double team_reward = recorder_.record_step(episode, out, actions);
  if (opt_.persist_every > 0 && out.step % opt_.persist_every == 0 && !episode.done()) persist(play.e, play.team, episode);
  publish_results(play.e, out, play.team);
  if (!episode.done()) open_step(play);
  publish_frame(play.e, episode, team_reward);
  if (opt_.progress) {
    std::printf("progress %d %d %d %d %.6f %.3f\n", play.e - opt_.first_episode + 1, opt_.episodes, out.step,
                config_.episode.max_steps, out.metrics.clean_fraction, recorder_.total_reward());
    std::fflush(stdout);
  }
  return true;
}

// The step's counters: its round trip when every action came in lockstep, or who was missing.
void ServerCore::count_step(const EpisodePlay& play, bool all_in, Clock::time_point opened,
                            const std::vector<std::uint32_t>& missing) {
  const bool lockstep = opt_.mode == Mode::lockstep;
  if (lockstep && all_in) {
    round_trip_us_.push_back(std::chrono::duration<double, std::micro>(Clock::now() - opened).count());
    round_trip_histogram_.add(round_trip_us_.back() * 1e-6);
  } else if (!all_in) {
    ++steps_with_missing_actions_;
    if (lockstep) {
      spdlog::warn("server: episode {} step {}: no action from agent(s) [{}] within {} ms; they stay put", play.e,
                   play.episode.steps_taken(), fmt::join(missing, ","), opt_.action_timeout_ms);
    }
  }
  ++steps_played_;
}

// Folds the newest observed clusters into the heatmap (wifi crowd only).
void ServerCore::fold_observed(sim::Episode& ep) {
  if (opt_.crowd != CrowdKind::wifi) return;
  std::vector<sim::ObservedGroup> cells;
  {
    std::lock_guard<std::mutex> lock(wifi_mutex_);
    if (wifi_.observations == 0) return;  // nothing seen yet
    cells = wifi_.latest;
  }
  wifi_.clusters_folded += ep.deposit_observed(cells);
  ++wifi_.updates_folded;
}

// Handles events until `done()` holds or the deadline passes; returns done().
bool ServerCore::pump_until(Clock::time_point deadline, const std::function<bool()>& done) {
  while (!done()) {
    if (stop_) return false;
    heartbeat_.beat(status_);
    port_->handle_next_event(std::min(deadline, Clock::now() + std::chrono::milliseconds(100)));
    if (Clock::now() >= deadline) return done();
  }
  return true;
}

bool ServerCore::wait_for_agents(std::size_t needed) {
  status_ = fmt::format("waiting for {} agent(s)", needed);
  const auto deadline = Clock::now() + std::chrono::seconds(opt_.join_timeout_s);
  return pump_until(deadline, [&] { return live_agents().size() >= needed; });
}

// A resumed episode: its team, as many as come back within the join timeout.
void ServerCore::wait_for_team(const std::vector<std::uint32_t>& team) {
  status_ = fmt::format("waiting for agents [{}] to resume episode {}", fmt::join(team, ","), resumed_->next_episode);
  const auto back = [&] {
    std::lock_guard<std::mutex> lock(state_mutex_);
    return std::all_of(team.begin(), team.end(), [&](std::uint32_t id) {
      const AgentInfo* a = registry_.find(id);
      return a && a->alive;
    });
  };
  if (!pump_until(Clock::now() + std::chrono::seconds(opt_.join_timeout_s), back) && !stop_) {
    spdlog::warn("server: not every agent of [{}] is back within {} s; the episode goes on, the missing ones stay put",
                 fmt::join(team, ","), opt_.join_timeout_s);
  }
}

// A wifi crowd: the first episode waits (up to the join timeout) for railsan-wifi's first update,
// rather than cleaning a station it has not seen yet.
void ServerCore::wait_for_wifi() {
  const auto seen = [&] {
    std::lock_guard<std::mutex> lock(wifi_mutex_);
    return wifi_.observations > 0;
  };
  if (seen()) return;
  spdlog::info("server: waiting for railsan-wifi's first cluster update (railsan/clusters)");
  if (!pump_until(Clock::now() + std::chrono::seconds(opt_.join_timeout_s), seen) && !stop_) {
    spdlog::warn("server: no cluster update within {} s; the episodes start from an empty heatmap", opt_.join_timeout_s);
  }
}

std::string ServerCore::policy_label(const std::vector<std::uint32_t>& team) const {
  std::lock_guard<std::mutex> lock(state_mutex_);
  std::vector<std::string> names;
  for (auto id : team) {
    // A resumed episode goes on without a robot that did not come back: it is not registered.
    const AgentInfo* a = registry_.find(id);
    if (a == nullptr) continue;
    if (std::find(names.begin(), names.end(), a->policy) == names.end()) names.push_back(a->policy);
  }
  return names.empty() ? "none" : fmt::format("{}", fmt::join(names, "+"));
}

void ServerCore::publish_control(protocol::EpisodeEvent kind, int episode, const sim::Episode* ep,
                                 const std::vector<std::uint32_t>& team) {
  protocol::EpisodeControl c;
  c.run_id = run_id_;
  c.event = kind;
  c.episode = static_cast<std::uint32_t>(episode);
  c.max_steps = static_cast<std::uint32_t>(config_.episode.max_steps);
  c.footprint_radius_cells = config_.cleaning.footprint_radius_cells;
  if (ep) {
    c.seed = ep->seed();
    for (std::size_t i = 0; i < team.size(); ++i) {
      c.team.push_back({team[i], static_cast<std::uint32_t>(i), ep->robots()[i], ep->bodies()[i]});
    }
    c.steps = static_cast<std::uint32_t>(ep->steps_taken());
    c.reached_goal = ep->reached_goal();
    c.clean_fraction = ep->metrics().clean_fraction;
    c.priority_left = ep->metrics().priority_left;
    c.total_reward = recorder_.total_reward();
  }
  port_->publish_control(c);
}

void ServerCore::publish_frame(int episode, const sim::Episode& ep, double team_reward) {
  protocol::HeatmapFrame f;
  f.run_id = run_id_;
  f.episode = static_cast<std::uint32_t>(episode);
  f.step = static_cast<std::uint32_t>(ep.steps_taken());
  f.rows = static_cast<std::uint32_t>(map_->rows());
  f.cols = static_cast<std::uint32_t>(map_->cols());
  f.priority_q = protocol::quantize_priority(ep.priority());
  f.clean_fraction = ep.metrics().clean_fraction;
  f.priority_left = ep.metrics().priority_left;
  f.team_reward = team_reward;
  f.total_reward = recorder_.total_reward();
  f.done = ep.done();
  f.reached_goal = ep.reached_goal();
  f.robots = ep.robots();
  port_->publish_frame(std::move(f));
  publish_status(static_cast<std::uint32_t>(episode), static_cast<std::uint32_t>(ep.steps_taken()), ep.done());
}

// Observers get the counters at most 5 times a second (a status per step would double the
// server's writes at 1000 steps a second), and always at an episode's end.
void ServerCore::publish_status(std::uint32_t episode, std::uint32_t step, bool now) {
  static constexpr auto kStatusPeriod = std::chrono::milliseconds(200);
  status_episode_ = episode;
  status_step_ = step;
  if (!now && Clock::now() - last_status_ < kStatusPeriod) return;
  last_status_ = Clock::now();
  protocol::ServerStatus s;
  s.run_id = run_id_;
  s.episode = episode;
  s.step = step;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    s.agents_alive = static_cast<std::uint32_t>(registry_.live_agents().size());
    s.agents_lost = agents_lost_;
    for (int k = 0; k < kRejectionKinds; ++k) {
      const auto r = static_cast<Rejection>(k);
      s.rejected.emplace_back(name_of(r), rejections_[r]);
    }
  }
  s.steps_played = steps_played_;
  s.steps_with_missing_actions = steps_with_missing_actions_;
  s.round_trip = round_trip_histogram_;
  port_->publish_status(s);
}

void ServerCore::publish_results(int episode, const sim::StepOutcome& out, const std::vector<std::uint32_t>& team) {
  const std::vector<double>& returns = recorder_.robot_returns();
  for (std::size_t i = 0; i < team.size(); ++i) {
    const sim::RobotStep& r = out.robots[i];
    port_->publish_result({team[i], run_id_, static_cast<std::uint32_t>(episode), static_cast<std::uint32_t>(out.step),
                           r.position, r.moved, r.acted, r.cleaned, r.cp, r.reward, out.done, returns.at(i)});
  }
}

}  // namespace railsan::server
