// ServerCore: construction and the persisted state (--resume).
#include "server_core.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "config/config_io.h"
#include "mapio/map_loader.h"
#include "protocol/codec.h"

namespace railsan::server {
namespace {

sim::SimConfig load_config(const ServerOptions& opt) {
  sim::SimConfig c = opt.config_path.empty() ? sim::SimConfig{} : config::load_sim_config(opt.config_path);
  for (const auto& o : opt.overrides) config::apply_override(c, o);
  sim::require_valid(c);
  // A wifi crowd is observed, not simulated: no moving clusters of the config's own. The
  // episode's starting dirt (clusters.*) stays: what the day has left so far, which the observed
  // crowd adds to. Without it a station is 98% clean at step 0 (--set clusters.probability=0).
  if (opt.crowd == CrowdKind::wifi) c.crowd.moving = false;
  return c;
}

}  // namespace

ServerCore::ServerCore(const ServerOptions& opt, const std::atomic<bool>& stop, std::uint32_t run_id)
    : opt_(opt),
      stop_(stop),
      config_(load_config(opt)),
      map_(std::make_shared<const sim::StationMap>(mapio::load_station_map(opt.map_path))),
      run_id_(run_id),
      map_hash_(protocol::map_hash(*map_)),
      hello_terms_{protocol::kProtocolVersion, run_id_, static_cast<std::uint32_t>(map_->rows()),
                   static_cast<std::uint32_t>(map_->cols()), map_hash_, config_.cleaning.footprint_radius_cells},
      registry_(static_cast<std::size_t>(opt.max_agents)),
      resumed_(load_resumable_state()),
      folder_(open_folder()),
      recorder_(folder_.get(), opt.frame_every_steps, opt.cell_px) {
  restore_counters();
}

std::filesystem::path ServerCore::state_file() const { return std::filesystem::path(opt_.out) / "server-state.bin"; }

checkpoint::Fingerprint ServerCore::fingerprint() const {
  return {map_hash_, opt_.seed, checkpoint::config_digest(config_), opt_.episodes, opt_.first_episode,
          std::string(to_string(opt_.crowd)), opt_.min_agents};
}

// --resume and a state file in the run folder: the state, if it is this run's (else an error
// naming what differs). Runs in the member initializers, after map_ and config_.
std::optional<checkpoint::ServerState> ServerCore::load_resumable_state() {
  std::error_code ec;
  if (!opt_.resume || !std::filesystem::exists(state_file(), ec)) return std::nullopt;
  checkpoint::ServerState st = checkpoint::load_server_state(state_file(), *map_);
  if (auto why = checkpoint::fingerprint_mismatch(st.fingerprint, fingerprint())) {
    throw std::runtime_error(fmt::format("{}: cannot resume: it is the state of another run ({}); use another --out, "
                                         "or --force without --resume to start afresh",
                                         state_file().string(), *why));
  }
  if (st.in_episode && (st.team.size() != st.episode.robots.size() || st.next_episode < opt_.first_episode ||
                        st.next_episode >= opt_.first_episode + opt_.episodes)) {
    throw std::runtime_error(fmt::format("{}: cannot resume: episode {} with {} agent(s) for {} robot(s) does not fit "
                                         "this run", state_file().string(), st.next_episode, st.team.size(),
                                         st.episode.robots.size()));
  }
  return st;
}

std::unique_ptr<runlog::RunFolder> ServerCore::open_folder() {
  if (!resumed_) return std::make_unique<runlog::RunFolder>(opt_.out, opt_.force);
  return std::make_unique<runlog::RunFolder>(
      opt_.out, runlog::CsvSizes{resumed_->episodes_csv_bytes, resumed_->steps_csv_bytes, resumed_->timeline_csv_bytes});
}

sim::Episode ServerCore::restore_episode(const sim::EpisodeSnapshot& snapshot) {
  try {
    return sim::Episode::restore(map_, config_, snapshot);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(fmt::format("{}: cannot resume its episode: {}", state_file().string(), e.what()));
  }
}

// The episode rows the run folder kept (a resumed run's summary covers every episode). A row the
// run was killed in the middle of writing is left out; anything else wrong with the file stops
// the resume with an error naming the line.
std::vector<runlog::EpisodeRow> ServerCore::finished_rows() const {
  const auto file = std::filesystem::path(opt_.out) / "episodes.csv";
  runlog::CsvRead<runlog::EpisodeRow> read = runlog::read_episodes(file, runlog::LastLine::may_be_cut_off);
  if (read.dropped_line) spdlog::warn("server: {}:{}: left out a row cut off in the middle", file.string(), read.dropped_line);
  return std::move(read.rows);
}

void ServerCore::restore_counters() {
  if (!resumed_) return;
  counters_ = resumed_->counters;
  agents_lost_ = counters_["agents_lost"];
  steps_with_missing_actions_ = counters_["steps_with_missing_actions"];
  telemetry_rejected_ = counters_["telemetry_rejected"];
  steps_played_ = counters_["steps_played"];
  for (int k = 0; k < kRejectionKinds; ++k) {
    const auto r = static_cast<Rejection>(k);
    rejections_.set(r, counters_[std::string("rejected.") + name_of(r)]);
  }
  episodes_done_ = resumed_->episodes_done;
}

void ServerCore::save_state(checkpoint::ServerState& st) {
  if (opt_.persist_every <= 0) return;
  st.fingerprint = fingerprint();
  st.episodes_done = episodes_done_;
  const runlog::CsvSizes sizes = folder_->flush();
  st.episodes_csv_bytes = sizes.episodes;
  st.steps_csv_bytes = sizes.steps;
  st.timeline_csv_bytes = sizes.timeline;
  counters_["steps_with_missing_actions"] = steps_with_missing_actions_;
  counters_["telemetry_rejected"] = telemetry_rejected_ + telemetry_refused_;
  counters_["steps_played"] = steps_played_;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    counters_["agents_lost"] = agents_lost_;
    for (int k = 0; k < kRejectionKinds; ++k) {
      const auto r = static_cast<Rejection>(k);
      counters_[std::string("rejected.") + name_of(r)] = rejections_[r];
    }
  }
  st.counters = counters_;
  try {
    checkpoint::save_server_state(state_file(), st);
  } catch (const std::exception& e) {
    // The run goes on; only a restart would lose more than it should.
    spdlog::error("server: cannot persist the state: {}", e.what());
  }
}

// In an episode: its state now.
void ServerCore::persist(int e, const std::vector<std::uint32_t>& team, const sim::Episode& episode) {
  checkpoint::ServerState st;
  st.next_episode = e;
  st.in_episode = true;
  st.team = team;
  st.episode = episode.snapshot();
  st.total_reward = recorder_.total_reward();
  st.robot_returns = recorder_.robot_returns();
  save_state(st);
}

// Between episodes (or at the end of the run): the next one starts afresh.
void ServerCore::persist_between(int next_episode, bool finished) {
  checkpoint::ServerState st;
  st.next_episode = next_episode;
  st.finished = finished;
  save_state(st);
}

}  // namespace railsan::server
