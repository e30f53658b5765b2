#include "agent_app.h"

#include <atomic>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <variant>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "app/process.h"
#include "checkpoint/checkpoint.h"
#include "dds/node.h"
#include "dqn/dqn_policy.h"
#include "policy/policy.h"
#include "protocol/codec.h"
#include "runner/policies.h"
#include "sim/episode.h"
#include "sim/seeds.h"

namespace railsan::agent {
namespace {
using Clock = std::chrono::steady_clock;
using Event = std::variant<msg::StationMap, msg::EpisodeControl, msg::HeatmapFrame, msg::AgentResult, std::string>;

class Agent {
 public:
  Agent(const AgentOptions& opt, const std::atomic<bool>& stop)
      : opt_(opt),
        stop_(stop),
        incarnation_(std::random_device{}() | (static_cast<std::uint64_t>(std::random_device{}()) << 32)),
        session_(std::make_unique<Session>(*this)) {
    session_->start_readers(*this);
  }

  int run() {
    spdlog::info("agent {}: policy {}, domain {}, waiting for the server's map", opt_.id, opt_.policy, opt_.domain);
    std::unique_lock<std::mutex> lock(mutex_);
    app::Heartbeat heartbeat(opt_.heartbeat);
    while (!stop_ && !run_over_ && fatal_.empty()) {
      if (server_lost_at_ && Clock::now() - *server_lost_at_ > kReconnectAfter) {
        lock.unlock();
        reconnect(fmt::format("no server for {} s", kReconnectAfter.count()));
        lock.lock();
        continue;
      }
      // With DDS-Security, Fast DDS 2.9 sometimes leaves an authentication handshake stalled (seen:
      // 1 of 8 agents never matched the server in a minute); a new participant handshakes afresh.
      if (!opt_.security_dir.empty() && !map_ && Clock::now() - session_started_ > kSecureRejoinAfter) {
        lock.unlock();
        reconnect(fmt::format("no station map {} s after joining the secured domain", kSecureRejoinAfter.count()));
        lock.lock();
        continue;
      }
      heartbeat.beat(!map_ ? std::string("waiting for the server")
                           : in_episode_ ? fmt::format("run {:08x} episode {}", run_id_, episode_)
                                         : fmt::format("run {:08x} between episodes", run_id_));
      run_over_changed_.wait_for(lock, std::chrono::milliseconds(100));
    }
    if (!fatal_.empty()) {
      spdlog::error("agent {}: {}", opt_.id, fatal_);
      return 1;
    }
    if (!run_over_) {
      save_checkpoint(true);  // interrupted: keep what was learnt
      return 130;
    }
    return 0;
  }

 private:
  void handle(Event e, const std::string& writer = {}) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!fatal_.empty()) return;
    if (!writer.empty()) server_ = writer;
    try {
      dispatch(e);
    } catch (const std::exception& err) {
      // A checkpoint that cannot be read or written: this robot cannot do what it was asked.
      fatal_ = err.what();
      run_over_changed_.notify_all();
    }
  }

  void dispatch(Event& e) {
    if (const auto* m = std::get_if<msg::StationMap>(&e)) return on_map(*m);
    if (const auto* c = std::get_if<msg::EpisodeControl>(&e)) return on_control(*c);
    if (auto* f = std::get_if<msg::HeatmapFrame>(&e)) return on_frame(std::move(*f));
    if (const auto* r = std::get_if<msg::AgentResult>(&e)) return on_result(*r);
    if (const auto* lost = std::get_if<std::string>(&e); lost && *lost == server_) {
      spdlog::warn("agent {}: the server left; waiting for a server to publish a map", opt_.id);
      server_lost_at_ = Clock::now();
    }
  }

  void on_map(const msg::StationMap& m) {
    if (m.protocol() != protocol::kProtocolVersion) {
      return spdlog::warn("agent {}: ignored a map of protocol {} (this agent speaks {})", opt_.id, m.protocol(),
                          protocol::kProtocolVersion);
    }
    try {
      if (m.rows() == 0 || m.cols() == 0 || m.rows() > sim::kMaxMapSide || m.cols() > sim::kMaxMapSide) {
        throw protocol::DecodeError(fmt::format("map size {} x {} is outside 1..{}", m.rows(), m.cols(), sim::kMaxMapSide));
      }
      auto map = std::make_shared<sim::StationMap>();
      map->free = protocol::unpack_free_mask(m.free_bits(), static_cast<int>(m.rows()), static_cast<int>(m.cols()));
      map->resolution_m = m.resolution_m();
      map->name = m.name();
      if (protocol::map_hash(*map) != m.map_hash()) throw protocol::DecodeError("map hash does not match its mask");
      map_ = std::move(map);
    } catch (const protocol::DecodeError& err) {
      return spdlog::warn("agent {}: ignored a broken station map: {}", opt_.id, err.what());
    }
    run_id_ = m.run_id();
    in_episode_ = false;
    msg::AgentHello h;
    h.agent_id(opt_.id);
    h.protocol(protocol::kProtocolVersion);
    h.incarnation(incarnation_);
    h.policy(opt_.policy);
    h.run_id(run_id_);
    h.map_rows(m.rows());
    h.map_cols(m.cols());
    h.map_hash(m.map_hash());
    h.footprint_radius_cells(opt_.footprint_radius_cells);
    h.speed_cells(opt_.speed_cells);
    server_lost_at_.reset();
    if (session_) session_->hello.write(h);
    spdlog::info("agent {}: got station '{}' ({} x {}) of run {:08x}; said hello", opt_.id, protocol::printable(m.name()),
                 m.rows(), m.cols(), run_id_);
  }

  void on_control(const msg::EpisodeControl& c) {
    if (!map_ || c.run_id() != run_id_) return;
    if (c.event() == msg::RUN_END) {
      spdlog::info("agent {}: the server ended the run", opt_.id);
      save_checkpoint(true);
      run_over_ = true;
      run_over_changed_.notify_all();
      return;
    }
    if (c.event() == msg::EPISODE_END) {
      if (c.episode() == episode_) in_episode_ = false;
      return;
    }
    if (c.event() != msg::EPISODE_START) {
      // Decoded from a value outside the enum (a hostile or newer writer): not a start.
      return spdlog::warn("agent {}: ignored an episode control of unknown event {}", opt_.id, static_cast<int>(c.event()));
    }
    for (const msg::TeamMember& m : c.team()) {
      if (m.agent_id() != opt_.id) continue;
      if (in_episode_ && c.episode() == episode_) return;  // a repeat (transient-local catch-up)
      if (!sim::valid_body({m.footprint_radius_cells(), m.speed_cells()})) {
        return spdlog::warn("agent {}: ignored an episode start with a body of footprint {}, speed {}", opt_.id,
                            m.footprint_radius_cells(), m.speed_cells());
      }
      episode_ = c.episode();
      in_episode_ = true;
      position_ = {m.row(), m.col()};
      robot_index_ = static_cast<int>(m.robot_index());
      team_size_ = c.team().size();
      known_step_ = 0;
      acted_step_.reset();
      if (dqn_ && m.footprint_radius_cells() != footprint_radius_) {
        // The network's footprint channel and the checkpoint are for one body.
        fatal_ = fmt::format("the server gave this robot a footprint radius of {} after {}", m.footprint_radius_cells(),
                             footprint_radius_);
        run_over_changed_.notify_all();
        return;
      }
      footprint_radius_ = m.footprint_radius_cells();
      speed_ = m.speed_cells();
      if (!policy_) {
        // Created at the first episode, which brings the footprint; a learner keeps learning across
        // episodes from then on.
        policy_ = runner::make_robot_policy(opt_.policy, map_, footprint_radius_, sim::learner_seed(c.seed(), opt_.id),
                                            opt_.dqn_preset);
        dqn_ = dynamic_cast<dqn::DqnPolicy*>(policy_.get());
        load_checkpoint();
      }
      episode_return_ = 0.0;
      policy_->reset(sim::agent_seed(c.seed(), static_cast<int>(m.robot_index())));
      frame_.reset();
      spdlog::debug("agent {}: episode {} starts at ({}, {})", opt_.id, episode_, position_.row, position_.col);
      if (early_frame_ && early_frame_->run_id() == run_id_ && early_frame_->episode() == episode_) {
        msg::HeatmapFrame f = std::move(*early_frame_);
        early_frame_.reset();
        on_frame(std::move(f));
      }
      return;
    }
  }

  void on_frame(msg::HeatmapFrame&& f) {
    if (map_ && f.run_id() == run_id_ && f.episode() > episode_) {
      // The first frame of an episode whose start has not arrived yet: the topics are repaired
      // independently, so under packet loss the frame can overtake its episode start. Kept (the
      // newest only) for that start; the server sends it once, and waits for this robot's action.
      early_frame_ = std::move(f);
      return;
    }
    if (!in_episode_ || f.run_id() != run_id_ || f.episode() != episode_) return;
    if (f.rows() != static_cast<std::uint32_t>(map_->rows()) || f.cols() != static_cast<std::uint32_t>(map_->cols()) ||
        f.priority_q().size() != map_->free.total()) {
      ++broken_frames_;
      return spdlog::warn("agent {}: ignored a heatmap of {} x {} with {} values (the map is {} x {})", opt_.id, f.rows(),
                          f.cols(), f.priority_q().size(), map_->rows(), map_->cols());
    }
    if (f.done()) {
      in_episode_ = false;
      return;
    }
    if (f.robots().size() != team_size_ ||
        std::any_of(f.robots().begin(), f.robots().end(), [&](const msg::RobotCell& c) {
          return !map_->in_bounds({c.row(), c.col()});
        })) {
      ++broken_frames_;
      return spdlog::warn("agent {}: ignored a heatmap whose {} robot cells do not match the team of {} on the map",
                          opt_.id, f.robots().size(), team_size_);
    }
    frame_ = std::move(f);
    maybe_act();
  }

  void on_result(const msg::AgentResult& r) {
    if (!in_episode_ || r.run_id() != run_id_ || r.episode() != episode_) return;
    if (r.step() <= known_step_ && known_step_ != 0) return;
    position_ = {r.row(), r.col()};
    known_step_ = r.step();
    episode_return_ += r.reward();
    if (r.acted()) policy_->feedback(r.reward(), r.done());
    if (r.done()) {
      in_episode_ = false;
      end_episode(r.step());
      return;
    }
    maybe_act();
  }

  // dqn: starts from the team folder's checkpoint when there is one (evaluation requires one).
  void load_checkpoint() {
    if (!dqn_) return;
    if (opt_.eval) dqn_->set_learning(false);
    if (opt_.load_dir.empty()) return;
    const auto file = checkpoint::agent_checkpoint(opt_.load_dir, opt_.id);
    std::error_code ec;
    if (!std::filesystem::exists(file, ec)) {
      if (opt_.eval) throw std::runtime_error(fmt::format("evaluation needs a checkpoint, and {} does not exist", file.string()));
      spdlog::info("agent {}: no checkpoint at {}; starting a new learner", opt_.id, file.string());
      return;
    }
    const checkpoint::Provenance p = checkpoint::load(file, dqn_->learner(), footprint_radius_);
    episodes_before_ = p.episodes;
    std::string replay_note;
    const auto replay = checkpoint::agent_replay(opt_.load_dir, opt_.id);
    if (!opt_.eval && std::filesystem::exists(replay, ec)) {
      checkpoint::load_replay(replay, dqn_->learner().replay(), map_->rows(), map_->cols());
      replay_note = fmt::format(", replay of {} transitions", dqn_->learner().replay().size());
    }
    if (p.map_hash != protocol::map_hash(*map_)) {
      spdlog::warn("agent {}: {} was trained on station '{}' ({} x {}), not this one; it still loads (the network sees "
                   "a window, not the whole map)", opt_.id, file.string(), p.station, p.map_rows, p.map_cols);
    }
    spdlog::info("agent {}: loaded {} ({} episodes, {} transitions, {} training steps{}){}", opt_.id, file.string(),
                 p.episodes, dqn_->learner().env_steps(), dqn_->learner().train_steps(), replay_note,
                 opt_.eval ? "; evaluating: greedy, no learning" : "");
  }

  // Writes the checkpoint (at the end, also the replay when asked). Only learning robots do.
  void save_checkpoint(bool final) {
    if (!dqn_ || opt_.save_dir.empty() || !dqn_->learning() || !map_) return;
    const checkpoint::Provenance p =
        checkpoint::provenance_for(opt_.id, *map_, episodes_before_ + episodes_played_);
    const auto file = checkpoint::agent_checkpoint(opt_.save_dir, opt_.id);
    checkpoint::save(file, dqn_->learner(), footprint_radius_, p);
    if (final && opt_.save_replay) {
      checkpoint::save_replay(checkpoint::agent_replay(opt_.save_dir, opt_.id), dqn_->learner().replay(), map_->rows(),
                              map_->cols());
    }
    spdlog::info("agent {}: saved {} after {} episode(s){}", opt_.id, file.string(), p.episodes,
                 final && opt_.save_replay ? " with its replay" : "");
  }

  void end_episode(std::uint32_t last_step) {
    ++episodes_played_;
    constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
    msg::AgentTelemetry t;
    t.agent_id(opt_.id);
    t.run_id(run_id_);
    t.episode(episode_);
    t.step(last_step);
    t.episode_return(episode_return_);
    t.loss(dqn_ && dqn_->learner().train_steps() > 0 ? dqn_->learner().last_loss() : kNone);
    t.mean_q(dqn_ && dqn_->learner().train_steps() > 0 ? dqn_->learner().last_mean_q() : kNone);
    t.epsilon(dqn_ ? (dqn_->learning() ? dqn_->learner().epsilon() : 0.0) : kNone);
    t.env_steps(dqn_ ? static_cast<std::uint64_t>(dqn_->learner().env_steps()) : 0);
    t.train_steps(dqn_ ? static_cast<std::uint64_t>(dqn_->learner().train_steps()) : 0);
    if (session_) session_->telemetry.write(t);
    if (opt_.checkpoint_every > 0 && episodes_played_ % static_cast<std::uint64_t>(opt_.checkpoint_every) == 0) {
      save_checkpoint(false);
    }
  }

  // Acts once per step, when both the frame and this robot's position for that step are known.
  void maybe_act() {
    if (!frame_ || frame_->step() != known_step_ || (acted_step_ && *acted_step_ == known_step_)) return;
    const cv::Mat1f priority =
        protocol::dequantize_priority(frame_->priority_q(), static_cast<int>(frame_->rows()), static_cast<int>(frame_->cols()));
    team_.clear();
    if (robot_index_ >= 0 && static_cast<std::size_t>(robot_index_) < frame_->robots().size()) {
      for (const msg::RobotCell& c : frame_->robots()) team_.push_back({c.row(), c.col()});
    }
    const sim::Action a = policy_->act(
        {priority, *map_, position_, footprint_radius_, static_cast<int>(known_step_), robot_index_, team_, speed_});
    msg::AgentAction m;
    m.agent_id(opt_.id);
    m.run_id(run_id_);
    m.episode(episode_);
    m.step(known_step_);
    m.action(static_cast<std::uint8_t>(a));
    if (session_) session_->action.write(m);
    acted_step_ = known_step_;
  }

  AgentOptions opt_;
  const std::atomic<bool>& stop_;
  std::unique_ptr<policy::Policy> policy_;
  dqn::DqnPolicy* dqn_ = nullptr;  // policy_, when it is a learner
  std::uint64_t episodes_before_ = 0;  // played before the checkpoint this learner started from
  std::uint64_t episodes_played_ = 0;
  double episode_return_ = 0.0;
  std::string fatal_;
  std::uint64_t incarnation_;
  std::shared_ptr<const sim::StationMap> map_;
  std::uint32_t run_id_ = 0;
  bool in_episode_ = false;
  bool run_over_ = false;
  std::uint32_t episode_ = 0;
  sim::Cell position_;
  int robot_index_ = 0;         // in the episode's team (ascending agent id)
  std::size_t team_size_ = 0;
  std::vector<sim::Cell> team_;  // every robot's cell at the frame being answered
  std::uint32_t known_step_ = 0;
  std::optional<std::uint32_t> acted_step_;
  int footprint_radius_ = 1;
  int speed_ = 1;
  std::optional<msg::HeatmapFrame> frame_;
  std::optional<msg::HeatmapFrame> early_frame_;  // a frame that came before its episode's start
  std::uint64_t broken_frames_ = 0;
  std::string server_;
  std::mutex mutex_;  // guards everything above; the readers' callbacks run on several threads
  std::condition_variable run_over_changed_;
  std::optional<Clock::time_point> server_lost_at_;  // the server's participant left, and no map since

  // The agent's DDS side: a participant, its writers, and (started once the session is in place,
  // so that no sample finds it missing) its readers. Rebuilt whole when the server stays lost.
  struct Session {
    explicit Session(Agent& a)
        : node(a.opt_.domain, fmt::format("railsan-agent-{}", a.opt_.id), [&a](const std::string& who) { a.handle(Event(who)); },
               dds::Security{a.opt_.security_dir, a.opt_.identity.empty() ? dds::agent_identity(a.opt_.id) : a.opt_.identity}),
          // In this robot's own partition: the server takes a hello for agent k only from there,
          // and with DDS-Security only agent k's permissions allow writing in it.
          hello(node, dds::kAgentHelloTopic, dds::agent_partition(a.opt_.id)),
          action(node, dds::kAgentActionTopic, dds::agent_partition(a.opt_.id)),
          telemetry(node, dds::kAgentTelemetryTopic, dds::agent_partition(a.opt_.id)) {}
    // Samples are handled right on Fast DDS's listener threads (one mutex keeps them in turn): a
    // hop to another thread per step would cost more than the policy itself.
    void start_readers(Agent& a) {
      map = std::make_unique<dds::Reader<msg::StationMap>>(node, dds::kStationMapTopic, [&a](msg::StationMap&& m, const auto& info) {
        a.handle(Event(std::move(m)), dds::participant_key(info));
      });
      control = std::make_unique<dds::Reader<msg::EpisodeControl>>(
          node, dds::kEpisodeControlTopic, [&a](msg::EpisodeControl&& c, const auto&) { a.handle(Event(std::move(c))); });
      frame = std::make_unique<dds::Reader<msg::HeatmapFrame>>(
          node, dds::kHeatmapTopic, [&a](msg::HeatmapFrame&& f, const auto&) { a.handle(Event(std::move(f))); });
      // Only this robot's results: they travel in its own partition, so it never receives (or sees)
      // the other robots'. The guard admits its own id only, so that a writer naming other ids in
      // this partition cannot fill the reader's instances (issue 16).
      const std::uint32_t id = a.opt_.id;
      result = std::make_unique<dds::Reader<msg::AgentResult>>(
          node, dds::kAgentResultTopic, [&a](msg::AgentResult&& r, const auto&) { a.handle(Event(std::move(r))); },
          dds::agent_partition(id), dds::Guarded{id, [id](dds::GuardDrop d, std::uint32_t other) {
            static std::atomic<std::uint64_t> refused{0};
            const std::uint64_t n = ++refused;
            if (n <= 5 || n % 1000 == 0) {
              spdlog::warn("agent {}: refused a result naming agent {} ({}; {} so far)", id, other, dds::name_of(d), n);
            }
          }});
    }
    ~Session() {  // readers first: their callbacks use the writers
      result.reset();
      frame.reset();
      control.reset();
      map.reset();
    }
    dds::Node node;
    dds::Writer<msg::AgentHello> hello;
    dds::Writer<msg::AgentAction> action;
    dds::Writer<msg::AgentTelemetry> telemetry;
    std::unique_ptr<dds::Reader<msg::StationMap>> map;
    std::unique_ptr<dds::Reader<msg::EpisodeControl>> control;
    std::unique_ptr<dds::Reader<msg::HeatmapFrame>> frame;
    std::unique_ptr<dds::Reader<msg::AgentResult>> result;
  };

  // The server has been gone for kReconnectAfter and no server has published a map: a new
  // participant. Fast DDS 2.9 does not always rediscover a peer whose lease expired while the
  // network was cut (measured: never within 15 s after a 4-10 s partition); a new participant is
  // discovered like any late joiner. Main thread only, without the mutex (the old session's
  // listeners may be waiting for it while it is torn down).
  void reconnect(const std::string& why) {
    std::unique_ptr<Session> old;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      old = std::move(session_);
      server_lost_at_.reset();
      in_episode_ = false;
      map_.reset();
    }
    spdlog::warn("agent {}: {}; rejoining the domain with a new participant", opt_.id, why);
    old.reset();
    session_started_ = Clock::now();
    auto fresh = std::make_unique<Session>(*this);
    Session* s = fresh.get();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      session_ = std::move(fresh);
    }
    s->start_readers(*this);
  }

  static constexpr std::chrono::seconds kReconnectAfter{3};
  static constexpr std::chrono::seconds kSecureRejoinAfter{8};
  Clock::time_point session_started_ = Clock::now();  // main thread: when the current participant joined
  std::unique_ptr<Session> session_;  // last: torn down first, before the state its callbacks touch
};

}  // namespace

int run_agent(const AgentOptions& options, const std::atomic<bool>& stop) {
  Agent agent(options, stop);
  const int status = agent.run();
  app::exit_within(std::chrono::seconds(10), status);  // the checkpoint is saved; the teardown must not hang
  return status;
}

}  // namespace railsan::agent
