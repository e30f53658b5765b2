#include "server_app.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <cstdio>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <thread>
#include <variant>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "app/process.h"
#include "checkpoint/server_state.h"
#include "config/config_io.h"
#include "dds/node.h"
#include "agent_readers.h"
#include "lockstep.h"
#include "mapio/map_loader.h"
#include "protocol/codec.h"
#include "runlog/run_folder.h"
#include "runner/recorder.h"
#include "runner/run_options.h"
#include "runner/summary.h"
#include "sim/episode.h"
#include "sim/seeds.h"
#include "wifi/wifi.h"

namespace railsan::server {
namespace {
using Clock = std::chrono::steady_clock;

struct HelloEvent {
  Hello hello;
  eprosima::fastrtps::rtps::GUID_t writer;  // the DataWriter it came from
};
struct WriterSeen {  // discovery announced a remote writer: its agent readers open, pending hellos are decided
  dds::Node::DiscoveredWriter writer;
};
struct LostEvent {
  std::string owner;
};
struct StepComplete {};
struct TelemetryEvent {
  msg::AgentTelemetry t;
  std::string owner;
};
using Event = std::variant<HelloEvent, LostEvent, StepComplete, TelemetryEvent, WriterSeen>;

// A CSV number; NaN (a value the policy does not have) as an empty field.
std::string csv_number(double v) { return std::isfinite(v) ? fmt::format("{:.9g}", v) : std::string(); }

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(p * static_cast<double>(v.size() - 1) + 0.5);
  return v[std::min(i, v.size() - 1)];
}

class Server {
 public:
  Server(const ServerOptions& opt, const std::atomic<bool>& stop)
      : opt_(opt),
        stop_(stop),
        config_(load_config(opt)),
        map_(std::make_shared<const sim::StationMap>(mapio::load_station_map(opt.map_path))),
        run_id_(fresh_run_id()),
        map_hash_(protocol::map_hash(*map_)),
        registry_(protocol::kProtocolVersion, run_id_, static_cast<std::uint32_t>(map_->rows()),
                  static_cast<std::uint32_t>(map_->cols()), map_hash_, config_.cleaning.footprint_radius_cells,
                  static_cast<std::size_t>(opt.max_agents)),
        resumed_(load_resumable_state()),
        folder_(open_folder()),
        recorder_(folder_.get(), opt.frame_every_steps, opt.cell_px),
        node_(opt.domain, "railsan-server", [this](const std::string& owner) { events_.push(LostEvent{owner}); },
              dds::Security{opt.security_dir, "server"}),
        map_writer_(node_, dds::kStationMapTopic),
        frame_writer_(node_, dds::kHeatmapTopic, {}, opt.keep_samples),
        control_writer_(node_, dds::kEpisodeControlTopic),
        // The agents write in their own partitions (agent/<id>); the server reads each agent's
        // with readers of its own (agent_readers.h). Actions are offered right on the listener
        // thread (under the state lock, which the main thread gives up only while it waits), and
        // the main thread is woken once per step, when the last one arrives: one wake-up instead
        // of one per agent.
        agent_readers_(node_, AgentReaders::Callbacks{
            [this](msg::AgentHello&& h, const dds::fdds::SampleInfo& info) {
              events_.push(HelloEvent{Hello{h.agent_id(), h.protocol(), h.incarnation(), h.policy(), h.run_id(),
                                            h.map_rows(), h.map_cols(), h.map_hash(), dds::participant_key(info),
                                            h.footprint_radius_cells(), h.speed_cells()},
                                      info.sample_identity.writer_guid()});
            },
            [this](msg::AgentAction&& a, const dds::fdds::SampleInfo& info) {
              std::lock_guard<std::mutex> lock(state_mutex_);
              on_action(ActionSample{a.agent_id(), a.run_id(), a.episode(), a.step(), static_cast<int>(a.action()),
                                     dds::participant_key(info)});
            },
            [this](msg::AgentTelemetry&& t, const dds::fdds::SampleInfo& info) {
              events_.push(TelemetryEvent{std::move(t), dds::participant_key(info)});
            },
            [this](const char* topic, dds::GuardDrop d, std::uint32_t id) { on_guard_drop(topic, d, id); }}) {
    node_.on_writer_discovered([this](dds::Node::DiscoveredWriter w) { events_.push(WriterSeen{std::move(w)}); });
    if (opt_.crowd == CrowdKind::wifi) {
      clusters_reader_ = std::make_unique<dds::Reader<msg::ClusterObservation>>(
          node_, dds::kClustersTopic, [this](msg::ClusterObservation&& o, const auto&) { on_clusters(o); });
    }
    restore_counters();
  }

  int run() {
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
      ++counter("resumes");
      spdlog::info("server: resuming the run in {} at episode {}{} ({} episode(s) done before)", opt_.out, first,
                   resumed_->in_episode ? fmt::format(" step {}", resumed_->episode.step) : std::string(),
                   result.episodes.size());
    }
    // A state from the start, so that a server that fails before its first episode (no agents
    // came) and is restarted with --resume goes on with this folder instead of refusing it.
    if (!resumed_) persist_between(first, false);
    publish_map();
    spdlog::info("server: run {:08x}, station '{}' {} x {}, domain {}, {} mode, waiting for {} agent(s)", run_id_,
                 map_->name, map_->rows(), map_->cols(), opt_.domain, to_string(opt_.mode), opt_.min_agents);
    int status = 0;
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
        spdlog::error("server: only {} of {} agent(s) joined within {} s", live_agents().size(), needed,
                      opt_.join_timeout_s);
        status = 1;
        break;
      }
      if (e == first && opt_.crowd == CrowdKind::wifi) wait_for_wifi();
      if (auto row = play_episode(e, resuming ? &*resumed_ : nullptr)) {
        result.episodes.push_back(*row);
      } else {
        break;  // interrupted
      }
    }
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

 private:
  static sim::SimConfig load_config(const ServerOptions& opt) {
    sim::SimConfig c = opt.config_path.empty() ? sim::SimConfig{} : config::load_sim_config(opt.config_path);
    for (const auto& o : opt.overrides) config::apply_override(c, o);
    sim::require_valid(c);
    // A wifi crowd is observed, not simulated: no moving clusters of the config's own. The
    // episode's starting dirt (clusters.*) stays: what the day has left so far, which the observed
    // crowd adds to. Without it a station is 98% clean at step 0 (--set clusters.probability=0).
    if (opt.crowd == CrowdKind::wifi) c.crowd.moving = false;
    return c;
  }
  static std::uint32_t fresh_run_id() {
    std::random_device rd;
    std::uint32_t id = 0;
    while (id == 0) id = rd();
    return id;
  }

  // ---- persisted state (--resume) ----

  std::filesystem::path state_file() const { return std::filesystem::path(opt_.out) / "server-state.bin"; }

  checkpoint::Fingerprint fingerprint() const {
    return {map_hash_, opt_.seed, checkpoint::config_digest(config_), opt_.episodes, opt_.first_episode,
            std::string(to_string(opt_.crowd)), opt_.min_agents};
  }

  // --resume and a state file in the run folder: the state, if it is this run's (else an error
  // naming what differs). Runs in the member initializers, after map_ and config_.
  std::optional<checkpoint::ServerState> load_resumable_state() {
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

  std::unique_ptr<runlog::RunFolder> open_folder() {
    if (!resumed_) return std::make_unique<runlog::RunFolder>(opt_.out, opt_.force);
    return std::make_unique<runlog::RunFolder>(
        opt_.out, runlog::CsvSizes{resumed_->episodes_csv_bytes, resumed_->steps_csv_bytes, resumed_->timeline_csv_bytes});
  }

  sim::Episode restore_episode(const sim::EpisodeSnapshot& snapshot) {
    try {
      return sim::Episode::restore(map_, config_, snapshot);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(fmt::format("{}: cannot resume its episode: {}", state_file().string(), e.what()));
    }
  }

  // The episode rows the run folder kept (a resumed run's summary covers every episode).
  std::vector<runlog::EpisodeRow> finished_rows() const {
    std::vector<runlog::EpisodeRow> rows;
    std::ifstream in(std::filesystem::path(opt_.out) / "episodes.csv");
    std::string line;
    std::getline(in, line);  // the header
    while (std::getline(in, line)) {
      try {
        const std::vector<std::string> f = runlog::parse_csv_line(line);
        if (f.size() != 9) throw std::invalid_argument("not 9 fields");
        rows.push_back({std::stoi(f[0]), std::stoull(f[1]), std::stoi(f[2]), f[3], std::stoi(f[4]), f[5] == "1",
                        std::stod(f[6]), std::stod(f[7]), std::stod(f[8])});
      } catch (const std::exception&) {
        spdlog::warn("server: {}/episodes.csv: skipped a row that does not parse: {}", opt_.out, line);
      }
    }
    return rows;
  }

  std::uint64_t& counter(const std::string& name) { return counters_[name]; }

  void restore_counters() {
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

  void save_state(checkpoint::ServerState& st) {
    if (opt_.persist_every <= 0) return;
    st.fingerprint = fingerprint();
    st.episodes_done = episodes_done_;
    const runlog::CsvSizes sizes = folder_->flush();
    st.episodes_csv_bytes = sizes.episodes;
    st.steps_csv_bytes = sizes.steps;
    st.timeline_csv_bytes = sizes.timeline;
    counter("agents_lost") = agents_lost_;
    counter("steps_with_missing_actions") = steps_with_missing_actions_;
    counter("telemetry_rejected") = telemetry_rejected_ + telemetry_refused_;
    counter("steps_played") = steps_played_;
    {
      std::lock_guard<std::mutex> lock(state_mutex_);
      for (int k = 0; k < kRejectionKinds; ++k) {
        const auto r = static_cast<Rejection>(k);
        counter(std::string("rejected.") + name_of(r)) = rejections_[r];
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
  void persist(int e, const std::vector<std::uint32_t>& team, const sim::Episode& episode) {
    checkpoint::ServerState st;
    st.next_episode = e;
    st.in_episode = true;
    st.team = team;
    st.episode = episode.snapshot();
    st.total_reward = recorder_.total_reward();
    save_state(st);
  }

  // Between episodes (or at the end of the run): the next one starts afresh.
  void persist_between(int next_episode, bool finished) {
    checkpoint::ServerState st;
    st.next_episode = next_episode;
    st.finished = finished;
    save_state(st);
  }

  void publish_map() {
    msg::StationMap m;
    m.protocol(protocol::kProtocolVersion);
    m.run_id(run_id_);
    m.name(map_->name);
    m.rows(static_cast<std::uint32_t>(map_->rows()));
    m.cols(static_cast<std::uint32_t>(map_->cols()));
    m.resolution_m(map_->resolution_m);
    m.origin_x_m(map_->origin_x_m);
    m.origin_y_m(map_->origin_y_m);
    m.origin_yaw_rad(map_->origin_yaw_rad);
    m.free_bits(protocol::pack_free_mask(map_->free));
    m.map_hash(map_hash_);
    map_writer_.write(m);
  }

  // A Fast DDS thread: a sample that an agent's reader refused (dds/agent_guard.h) never took an
  // instance; it is counted with the other rejections (telemetry with its own).
  void on_guard_drop(const char* topic, dds::GuardDrop d, std::uint32_t id) {
    if (std::string_view(topic) == dds::kAgentTelemetryTopic) {
      ++telemetry_refused_;
      return;
    }
    const std::string what = fmt::format("{} sample naming agent {} in another agent's partition", topic, id);
    std::lock_guard<std::mutex> lock(state_mutex_);
    reject(d == dds::GuardDrop::kNotThisAgent ? Rejection::kWrongPartition : Rejection::kMalformed, what);
  }

  void reject(Rejection r, const std::string& what) {
    const std::uint64_t n = rejections_.add(r);
    if (n <= 5 || n % 1000 == 0) spdlog::warn("server: rejected {} ({}; {} so far)", what, name_of(r), n);
  }

  std::vector<std::uint32_t> live_agents() {
    std::lock_guard<std::mutex> lock(state_mutex_);
    return registry_.live_agents();
  }

  // Main thread. The state lock covers our own state only, never a DDS call: a Fast DDS listener
  // thread may be waiting for it.
  void handle(const Event& event) {
    if (const auto* h = std::get_if<HelloEvent>(&event)) {
      on_hello(*h);
    } else if (const auto* w = std::get_if<WriterSeen>(&event)) {
      if (auto refused = agent_readers_.writer_seen(w->writer)) {
        std::lock_guard<std::mutex> lock(state_mutex_);
        reject(*refused == AgentReaders::Refusal::kParticipantLimit ? Rejection::kParticipantLimit : Rejection::kReaderLimit,
               fmt::format("a {} writer of participant {} in partitions [{}]", w->writer.topic, w->writer.owner,
                           protocol::printable(fmt::format("{}", fmt::join(w->writer.partitions, ",")))));
      }
      std::deque<HelloEvent> pending;
      pending.swap(pending_hellos_);
      for (const HelloEvent& p : pending) on_hello(p);
    } else if (const auto* t = std::get_if<TelemetryEvent>(&event)) {
      on_telemetry(*t);
    } else if (const auto* l = std::get_if<LostEvent>(&event)) {
      std::set<std::uint32_t> fleet;
      {
        std::lock_guard<std::mutex> lock(state_mutex_);
        for (std::uint32_t id : registry_.lose(l->owner)) {
          spdlog::warn("server: agent {} lost (its participant left or its lease expired); the run goes on without it", id);
          coordinator_.drop(id);
          ++agents_lost_;
        }
        for (const auto& [id, info] : registry_.agents()) fleet.insert(id);
      }
      // Not under the state lock: closing a reader waits for its callbacks, which may wait for it.
      agent_readers_.participant_lost(l->owner, [&](std::uint32_t id) { return fleet.count(id) > 0; });
    }
  }

  // Main thread. A hello counts only if it was written in the partition of the agent it names
  // (agent/<id>): with DDS-Security only agent k's certificate may write there, so no process
  // joins as another robot, and from then on only the participant that joined may act for it.
  void on_hello(const HelloEvent& h) {
    const std::optional<std::vector<std::string>> partitions = node_.writer_partitions(h.writer);
    if (!partitions) {  // the writer's discovery has not reached us yet: decide when it does
      if (pending_hellos_.size() >= kMaxPendingHellos) pending_hellos_.pop_front();
      pending_hellos_.push_back(h);
      return;
    }
    const std::string expected = dds::agent_partition(h.hello.agent_id);
    if (std::find(partitions->begin(), partitions->end(), expected) == partitions->end()) {
      reject(Rejection::kWrongPartition, fmt::format("hello from agent {} written outside partition {}", h.hello.agent_id,
                                                     expected));
      return;
    }
    bool joined = false;
    {
      std::lock_guard<std::mutex> lock(state_mutex_);
      const AgentInfo* before = registry_.find(h.hello.agent_id);
      const bool was_alive = before && before->alive && before->owner == h.hello.owner;
      if (auto r = registry_.offer(h.hello)) {
        reject(*r, fmt::format("hello from agent {}", h.hello.agent_id));
      } else {
        joined = !was_alive;
      }
    }
    if (joined) {
      result_writer(h.hello.agent_id);  // match its results partition before its first episode
      const sim::RobotBody body = registry_.find(h.hello.agent_id)->body;
      spdlog::info("server: agent {} joined (policy {}, footprint radius {}, speed {}); it plays from the next episode",
                   h.hello.agent_id, h.hello.policy, body.footprint_radius_cells, body.speed_cells);
    }
  }

  // Action listener thread, with the state lock held.
  void on_action(const ActionSample& a) {
    if (auto r = coordinator_.offer(a, registry_)) {
      reject(*r, fmt::format("action from agent {} for episode {} step {}", a.agent_id, a.episode, a.step));
    } else if (coordinator_.complete()) {
      events_.push(StepComplete{});
    }
  }

  // Handles events until `done()` holds or the deadline passes; returns done().
  template <class Done>
  bool pump_until(Clock::time_point deadline, Done done) {
    while (!done()) {
      if (stop_) return false;
      heartbeat_.beat(status_);
      const auto wake = std::min(deadline, Clock::now() + std::chrono::milliseconds(100));
      if (auto e = events_.pop_until(wake)) handle(*e);
      if (Clock::now() >= deadline) return done();
    }
    return true;
  }

  bool wait_for_agents(std::size_t needed) {
    status_ = fmt::format("waiting for {} agent(s)", needed);
    const auto deadline = Clock::now() + std::chrono::seconds(opt_.join_timeout_s);
    return pump_until(deadline, [&] { return live_agents().size() >= needed; });
  }

  // A resumed episode: its team, as many as come back within the join timeout.
  void wait_for_team(const std::vector<std::uint32_t>& team) {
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
  void wait_for_wifi() {
    const auto seen = [&] {
      std::lock_guard<std::mutex> lock(wifi_mutex_);
      return wifi_.observations > 0;
    };
    if (seen()) return;
    spdlog::info("server: waiting for railsan-wifi's first cluster update (railsan/clusters)");
    if (!pump_until(Clock::now() + std::chrono::seconds(opt_.join_timeout_s), seen) && !stop_) {
      spdlog::warn("server: no cluster update within {} s; the episodes start from an empty heatmap",
                   opt_.join_timeout_s);
    }
  }

  std::string policy_label(const std::vector<std::uint32_t>& team) {
    std::lock_guard<std::mutex> lock(state_mutex_);
    std::vector<std::string> names;
    for (auto id : team) {
      const std::string& p = registry_.find(id)->policy;
      if (std::find(names.begin(), names.end(), p) == names.end()) names.push_back(p);
    }
    return names.empty() ? "none" : fmt::format("{}", fmt::join(names, "+"));
  }

  void publish_control(msg::EpisodeEvent kind, int episode, const sim::Episode* ep, const std::vector<std::uint32_t>& team) {
    msg::EpisodeControl c;
    c.run_id(run_id_);
    c.event(kind);
    c.episode(static_cast<std::uint32_t>(episode));
    c.max_steps(static_cast<std::uint32_t>(config_.episode.max_steps));
    c.footprint_radius_cells(config_.cleaning.footprint_radius_cells);
    if (ep) {
      c.seed(ep->seed());
      for (std::size_t i = 0; i < team.size(); ++i) {
        msg::TeamMember m;
        m.agent_id(team[i]);
        m.robot_index(static_cast<std::uint32_t>(i));
        m.row(ep->robots()[i].row);
        m.col(ep->robots()[i].col);
        m.footprint_radius_cells(ep->bodies()[i].footprint_radius_cells);
        m.speed_cells(ep->bodies()[i].speed_cells);
        c.team().push_back(m);
      }
      c.steps(static_cast<std::uint32_t>(ep->steps_taken()));
      c.reached_goal(ep->reached_goal());
      c.clean_fraction(ep->metrics().clean_fraction);
      c.priority_left(ep->metrics().priority_left);
      c.total_reward(recorder_.total_reward());
    }
    control_writer_.write(c);
  }

  void publish_frame(int episode, const sim::Episode& ep, double team_reward) {
    msg::HeatmapFrame f;
    f.run_id(run_id_);
    f.episode(static_cast<std::uint32_t>(episode));
    f.step(static_cast<std::uint32_t>(ep.steps_taken()));
    f.rows(static_cast<std::uint32_t>(map_->rows()));
    f.cols(static_cast<std::uint32_t>(map_->cols()));
    f.priority_q(protocol::quantize_priority(ep.priority()));
    f.clean_fraction(ep.metrics().clean_fraction);
    f.priority_left(ep.metrics().priority_left);
    f.team_reward(team_reward);
    f.total_reward(recorder_.total_reward());
    f.done(ep.done());
    f.reached_goal(ep.reached_goal());
    for (const sim::Cell& c : ep.robots()) {
      msg::RobotCell rc;
      rc.row(c.row);
      rc.col(c.col);
      f.robots().push_back(rc);
    }
    frame_writer_.write(f);
  }

  // Each agent's results go to its own partition (created when it first joins).
  dds::Writer<msg::AgentResult>& result_writer(std::uint32_t agent_id) {
    auto& w = result_writers_[agent_id];
    if (!w) {
      w = std::make_unique<dds::Writer<msg::AgentResult>>(node_, dds::kAgentResultTopic, dds::agent_partition(agent_id),
                                                          opt_.keep_samples);
    }
    return *w;
  }

  void publish_results(int episode, const sim::StepOutcome& out,
                       const std::vector<std::uint32_t>& team) {
    for (std::size_t i = 0; i < team.size(); ++i) {
      const sim::RobotStep& r = out.robots[i];
      const cv::Rect fp = r.cleaned;
      msg::AgentResult m;
      m.agent_id(team[i]);
      m.run_id(run_id_);
      m.episode(static_cast<std::uint32_t>(episode));
      m.step(static_cast<std::uint32_t>(out.step));
      m.row(r.position.row);
      m.col(r.position.col);
      m.moved(r.moved);
      m.acted(r.acted);
      m.cleaned_row(fp.y);
      m.cleaned_col(fp.x);
      m.cleaned_rows(fp.height);
      m.cleaned_cols(fp.width);
      m.cp(r.cp);
      m.reward(r.reward);
      m.done(out.done);
      result_writer(team[i]).write(m);
    }
  }

  // Listener thread: keeps the newest observation's clusters as cells. A stale or repeated sample
  // (seq not above the last) is ignored; clusters that are not numbers, hold nobody, or fall off
  // the floor are dropped and counted.
  void on_clusters(const msg::ClusterObservation& o) {
    std::lock_guard<std::mutex> lock(wifi_mutex_);
    ++wifi_.samples;
    if (o.seq() <= wifi_.last_seq) {
      ++wifi_.rejected["stale"];
      return;
    }
    if (o.clusters().size() > kMaxObservedClusters) {
      ++wifi_.rejected["too_many_clusters"];
      return;
    }
    std::vector<sim::Cell> cells;
    for (const msg::ObservedCluster& c : o.clusters()) {
      const char* why = nullptr;
      const auto cell = observed_cluster_cell(*map_, c.x_m(), c.y_m(), c.radius_m(), c.people(), &why);
      if (!cell) {
        ++wifi_.rejected[why];
        continue;
      }
      cells.push_back(*cell);
    }
    wifi_.last_seq = o.seq();
    wifi_.latest = std::move(cells);
    ++wifi_.observations;
  }

  // Folds the newest observed clusters into the heatmap (wifi crowd only).
  void fold_observed(sim::Episode& ep) {
    if (opt_.crowd != CrowdKind::wifi) return;
    std::vector<sim::Cell> cells;
    {
      std::lock_guard<std::mutex> lock(wifi_mutex_);
      if (wifi_.observations == 0) return;  // nothing seen yet
      cells = wifi_.latest;
    }
    wifi_.clusters_folded += ep.deposit_observed(cells);
    ++wifi_.updates_folded;
  }

  // Plays episode e, or goes on with it from a persisted state.
  std::optional<runlog::EpisodeRow> play_episode(int e, const checkpoint::ServerState* from) {
    const std::vector<std::uint32_t> team = from ? from->team : live_agents();
    std::vector<sim::RobotBody> bodies;
    {
      std::lock_guard<std::mutex> lock(state_mutex_);
      for (auto id : team) bodies.push_back(registry_.find(id) ? registry_.find(id)->body : sim::RobotBody{});
    }
    sim::Episode episode = from ? restore_episode(from->episode)
                                : sim::Episode(map_, config_, std::move(bodies), sim::episode_seed(opt_.seed, e));
    if (from) {
      recorder_.resume(e, from->total_reward);
      spdlog::info("server: episode {}/{} resumes at step {} with agents [{}], seed {}", e, opt_.episodes,
                   episode.steps_taken(), fmt::join(team, ","), episode.seed());
    } else {
      fold_observed(episode);  // step 0: the crowd as last seen
      recorder_.begin(e, episode);
      spdlog::info("server: episode {}/{} starts with agents [{}], seed {}", e, opt_.episodes, fmt::join(team, ","),
                   episode.seed());
    }
    persist(e, team, episode);
    played_.insert(static_cast<std::uint32_t>(e));
    last_team_ = team;
    last_episode_ = static_cast<std::uint32_t>(e);
    publish_control(msg::EPISODE_START, e, &episode, team);
    const bool lockstep = opt_.mode == Mode::lockstep;
    auto open_step = [&] {
      std::lock_guard<std::mutex> lock(state_mutex_);
      coordinator_.begin(run_id_, static_cast<std::uint32_t>(e), static_cast<std::uint32_t>(episode.steps_taken()), team);
      for (auto id : team) {
        const AgentInfo* info = registry_.find(id);
        if (!info || !info->alive) coordinator_.drop(id);
      }
    };
    auto complete = [&] {
      std::lock_guard<std::mutex> lock(state_mutex_);
      return coordinator_.complete();
    };
    // The step opens before its frame goes out, so that no answer can arrive before it.
    open_step();
    publish_frame(e, episode, 0.0);
    while (!episode.done()) {
      status_ = fmt::format("run {:08x} episode {} step {}", run_id_, e, episode.steps_taken());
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
        persist(e, team, episode);  // the state before this step: a restart goes on from here
        return std::nullopt;
      }
      if (lockstep && all_in) {
        round_trip_us_.push_back(std::chrono::duration<double, std::micro>(Clock::now() - opened).count());
      } else if (!all_in) {
        ++steps_with_missing_actions_;
        if (lockstep) {
          spdlog::warn("server: episode {} step {}: no action from agent(s) [{}] within {} ms; they stay put", e,
                       episode.steps_taken(), fmt::join(missing, ","), opt_.action_timeout_ms);
        }
      }
      ++steps_played_;
      sim::StepOutcome out = episode.step(actions);
      if (opt_.crowd == CrowdKind::wifi && out.step % config_.crowd.update_period_steps == 0) {
        // The WiFi update period, as for the simulated moving crowd (case study 2).
        fold_observed(episode);
        out.metrics = episode.metrics();
        out.done = episode.done();
        out.reached_goal = episode.reached_goal();
      }
      const double team_reward = recorder_.record_step(episode, out, actions);
      if (opt_.persist_every > 0 && out.step % opt_.persist_every == 0 && !episode.done()) persist(e, team, episode);
      publish_results(e, out, team);
      if (!episode.done()) open_step();
      publish_frame(e, episode, team_reward);
      if (opt_.progress) {
        std::printf("progress %d %d %d %d %.6f %.3f\n", e - opt_.first_episode + 1, opt_.episodes, out.step, config_.episode.max_steps,
                    out.metrics.clean_fraction, recorder_.total_reward());
        std::fflush(stdout);
      }
    }
    const std::string label = policy_label(team);
    runlog::EpisodeRow row = recorder_.finish(episode, label);
    ++episodes_done_;
    persist_between(e + 1, false);
    publish_control(msg::EPISODE_END, e, &episode, team);
    policy_label_ = label;
    spdlog::info("server: episode {} ended after {} steps, {:.1f}% clean{}", e, episode.steps_taken(),
                 100.0 * episode.metrics().clean_fraction, episode.reached_goal() ? " (goal reached)" : "");
    return row;
  }

  // One row of telemetry.csv per agent and finished episode, from agents of this run only.
  void on_telemetry(const TelemetryEvent& ev) {
    const msg::AgentTelemetry& t = ev.t;
    bool known = false;
    {
      std::lock_guard<std::mutex> lock(state_mutex_);
      const AgentInfo* info = registry_.find(t.agent_id());
      known = info && info->owner == ev.owner;
    }
    // Only a row from the agent itself, of this run, for an episode played, and the first one for
    // that episode counts (a forged row must not use up the real one's place).
    const bool fresh = known && t.run_id() == run_id_ && played_.count(t.episode()) &&
                       telemetry_seen_.insert({t.episode(), t.agent_id()}).second;
    if (!fresh) {
      ++telemetry_rejected_;
      if (telemetry_rejected_ <= 5) {
        spdlog::warn("server: ignored telemetry from agent {} for episode {} (unknown sender, another run, an episode "
                     "not played, or a repeat)", t.agent_id(), t.episode());
      }
      return;
    }
    if (!telemetry_) {
      const auto path = std::filesystem::path(opt_.out) / "telemetry.csv";
      std::error_code ec;
      const bool append = resumed_ && std::filesystem::exists(path, ec);  // a resumed run goes on with its rows
      telemetry_ = std::make_unique<std::ofstream>(path, append ? std::ios::app : std::ios::trunc);
      if (!append) *telemetry_ << "episode,agent_id,steps,episode_return,epsilon,loss,mean_q,env_steps,train_steps\n";
      if (!*telemetry_) spdlog::error("server: cannot write {}/telemetry.csv; telemetry is not recorded", opt_.out);
    }
    *telemetry_ << t.episode() << ',' << t.agent_id() << ',' << t.step() << ',' << csv_number(t.episode_return()) << ','
                << csv_number(t.epsilon()) << ',' << csv_number(t.loss()) << ',' << csv_number(t.mean_q()) << ','
                << t.env_steps() << ',' << t.train_steps() << '\n';
    telemetry_->flush();
  }

  // Waits (up to 2 s) for the last episode's telemetry from every agent still alive that played it.
  void collect_last_telemetry() {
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

  // Every sample a reader saw, and what became of it (docs/run-folder.md).
  static nlohmann::json counts_json(const dds::ReaderCounts& c) {
    nlohmann::json dropped = nlohmann::json::object();
    for (int k = 0; k < dds::kGuardDropKinds; ++k) {
      dropped[dds::name_of(static_cast<dds::GuardDrop>(k))] = c.dropped[static_cast<std::size_t>(k)];
    }
    return {{"evaluated", c.evaluated}, {"refused", dropped}, {"taken", c.taken}, {"lost", c.lost},
            {"rejected_by_limits", c.rejected}};
  }

  // Lockstep: a run whose steps went without actions (robots standing still while they live) is a
  // failure, not a result: it is reported and the server exits with kStatusMissingActions.
  bool fleet_did_not_play() const {
    if (opt_.mode != Mode::lockstep || steps_played_ == 0) return false;
    return static_cast<double>(steps_with_missing_actions_) >
           opt_.max_missing_fraction * static_cast<double>(steps_played_);
  }

  void finish(const runner::RunResult& result) {
    if (!stop_) collect_last_telemetry();
    publish_control(msg::RUN_END, static_cast<int>(result.episodes.size()), nullptr, {});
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
    nlohmann::json rejected = nlohmann::json::object();
    std::uint64_t rejected_total = 0;
    {
      std::lock_guard<std::mutex> lock(state_mutex_);
      for (int k = 0; k < kRejectionKinds; ++k) rejected[name_of(static_cast<Rejection>(k))] = rejections_[static_cast<Rejection>(k)];
      rejected_total = rejections_.total();
    }
    summary["rejected"] = rejected;
    summary["agents_lost"] = agents_lost_;
    summary["first_episode"] = opt_.first_episode;
    summary["resumes"] = counters_.count("resumes") ? counters_.at("resumes") : 0;
    summary["telemetry_rows"] = telemetry_seen_.size();
    summary["telemetry_rejected"] = telemetry_rejected_ + telemetry_refused_;
    summary["crowd"] = std::string(to_string(opt_.crowd));
    if (opt_.crowd == CrowdKind::wifi) {
      std::lock_guard<std::mutex> lock(wifi_mutex_);
      summary["wifi"] = {{"samples", wifi_.samples},
                         {"observations", wifi_.observations},
                         {"last_seq", wifi_.last_seq},
                         {"updates_folded", wifi_.updates_folded},
                         {"clusters_folded", wifi_.clusters_folded},
                         {"rejected", wifi_.rejected}};
    }
    summary["steps_with_missing_actions"] = steps_with_missing_actions_;
    summary["steps_played"] = steps_played_;
    summary["dds"] = {{"agent_hello", counts_json(agent_readers_.counts(dds::kAgentHelloTopic))},
                      {"agent_action", counts_json(agent_readers_.counts(dds::kAgentActionTopic))},
                      {"agent_telemetry", counts_json(agent_readers_.counts(dds::kAgentTelemetryTopic))},
                      {"agent_reader_sets", agent_readers_.open_sets()}};
    summary["lockstep_round_trip_us"] = {{"p50", percentile(round_trip_us_, 0.5)},
                                         {"p90", percentile(round_trip_us_, 0.9)},
                                         {"p99", percentile(round_trip_us_, 0.99)},
                                         {"n", round_trip_us_.size()}};
    folder_->write_summary(summary);
    // Let the agents hear RUN_END before the participant goes away.
    control_writer_.flush(2000);
    spdlog::info("server: {} episode(s) written to {}; {} message(s) rejected", result.episodes.size(), opt_.out,
                 rejected_total);
  }

  ServerOptions opt_;
  const std::atomic<bool>& stop_;
  sim::SimConfig config_;
  std::shared_ptr<const sim::StationMap> map_;
  std::uint32_t run_id_;
  std::uint64_t map_hash_;
  AgentRegistry registry_;
  LockstepCoordinator coordinator_;
  RejectionCounts rejections_;
  static constexpr std::size_t kMaxPendingHellos = 1024;
  std::deque<HelloEvent> pending_hellos_;  // main thread: hellos whose writer is not yet discovered
  std::optional<checkpoint::ServerState> resumed_;  // --resume: the state the run goes on from
  std::unique_ptr<runlog::RunFolder> folder_;
  runner::EpisodeRecorder recorder_;
  std::vector<double> round_trip_us_;
  std::uint64_t agents_lost_ = 0;
  std::uint64_t steps_with_missing_actions_ = 0;
  std::uint64_t steps_played_ = 0;
  std::string policy_label_ = "none";
  std::set<std::uint32_t> played_;                                  // episodes played (main thread)
  std::set<std::pair<std::uint32_t, std::uint32_t>> telemetry_seen_;  // (episode, agent)
  std::vector<std::uint32_t> last_team_;
  std::uint32_t last_episode_ = 0;
  std::uint64_t telemetry_rejected_ = 0;
  std::atomic<std::uint64_t> telemetry_refused_{0};  // by the telemetry reader's guard (a Fast DDS thread)
  int episodes_done_ = 0;
  std::map<std::string, std::uint64_t> counters_;  // persisted with the state
  app::Heartbeat heartbeat_{opt_.heartbeat};
  std::string status_ = "starting";  // what the heartbeat says
  // --crowd wifi: what railsan-wifi sent and what became of it.
  struct WifiState {
    std::uint64_t samples = 0, observations = 0, last_seq = 0, updates_folded = 0, clusters_folded = 0;
    std::map<std::string, std::uint64_t> rejected;
    std::vector<sim::Cell> latest;
  };
  static constexpr std::size_t kMaxObservedClusters = 100'000;
  std::mutex wifi_mutex_;
  WifiState wifi_;
  std::unique_ptr<std::ofstream> telemetry_;
  dds::EventQueue<Event> events_;
  std::mutex state_mutex_;  // registry, coordinator, rejections, agents_lost_: main thread and action listener
  // DDS entities last: destroyed first, before the state their callbacks touch.
  dds::Node node_;
  dds::Writer<msg::StationMap> map_writer_;
  dds::Writer<msg::HeatmapFrame> frame_writer_;
  std::map<std::uint32_t, std::unique_ptr<dds::Writer<msg::AgentResult>>> result_writers_;  // one per agent partition
  dds::Writer<msg::EpisodeControl> control_writer_;
  std::unique_ptr<dds::Reader<msg::ClusterObservation>> clusters_reader_;  // --crowd wifi
  AgentReaders agent_readers_;
};

}  // namespace

int run_server(const ServerOptions& options, const std::atomic<bool>& stop) {
  Server server(options, stop);
  const int status = server.run();
  app::exit_within(std::chrono::seconds(10), status);  // everything is written; the teardown must not hang
  return status;
}

}  // namespace railsan::server
