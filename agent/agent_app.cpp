// The agent's DDS side: a participant, its readers and writers; their samples go to and from
// AgentCore through protocol/wire.h. What the robot does lives in agent_core.cpp; its policy and
// checkpoint files in robot_learner.cpp.
#include "agent_app.h"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <type_traits>
#include <variant>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "agent_core.h"
#include "app/process.h"
#include "dds/node.h"
#include "protocol/wire.h"
#include "robot_learner.h"
#include "ros2/goal_bridge.h"

namespace railsan::agent {
namespace {

// A map this agent can use (protocol::from_msg's checks: its protocol, size, mask and hash), or
// nothing, logged.
std::optional<protocol::StationMapSample> announcement_of(const msg::StationMap& m, std::uint32_t agent_id) {
  try {
    return protocol::from_msg(m);
  } catch (const protocol::DecodeError& err) {
    spdlog::warn("agent {}: ignored a station map: {}", agent_id, err.what());
    return std::nullopt;
  }
}

// ---- The participant ----

// What a Session's readers deliver to (on Fast DDS's threads).
class SampleSink {
 public:
  virtual ~SampleSink() = default;
  virtual void map(msg::StationMap&& m, const std::string& writer) = 0;
  virtual void control(msg::EpisodeControl&& c) = 0;
  virtual void frame(msg::HeatmapFrame&& f) = 0;
  virtual void result(msg::AgentResult&& r) = 0;
  virtual void participant_lost(const std::string& key) = 0;
};

// A participant, its writers, and (started once the session is in place, so that no sample finds
// it missing) its readers. Rebuilt whole when the agent rejoins.
struct Session {
  Session(const AgentOptions& opt, SampleSink& sink)
      : node(opt.domain, fmt::format("railsan-agent-{}", opt.id), [&sink](const std::string& who) { sink.participant_lost(who); },
             dds::Security{opt.security_dir, opt.identity.empty() ? dds::agent_identity(opt.id) : opt.identity}),
        // In this robot's own partition: the server takes a hello for agent k only from there,
        // and with DDS-Security only agent k's permissions allow writing in it.
        hello(node, dds::agent_partition(opt.id)),
        action(node, dds::agent_partition(opt.id)),
        telemetry(node, dds::agent_partition(opt.id)) {}

  // Samples are handled right on Fast DDS's listener threads (one mutex keeps them in turn): a
  // hop to another thread per step would cost more than the policy itself.
  void start_readers(std::uint32_t id, SampleSink& sink) {
    map = node.reader<dds::topics::StationMap>([&sink](msg::StationMap&& m, const auto& info) {
      sink.map(std::move(m), dds::participant_key(info));
    });
    control = node.reader<dds::topics::EpisodeControl>([&sink](msg::EpisodeControl&& c, const auto&) { sink.control(std::move(c)); });
    frame = node.reader<dds::topics::Heatmap>([&sink](msg::HeatmapFrame&& f, const auto&) { sink.frame(std::move(f)); });
    // Only this robot's results: they travel in its own partition, so it never receives (or sees)
    // the other robots'. The guard admits its own id only, so that a writer naming other ids in
    // this partition cannot fill the reader's instances (issue 16).
    result = node.reader<dds::topics::AgentResult>([&sink](msg::AgentResult&& r, const auto&) { sink.result(std::move(r)); },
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
  dds::Writer<dds::topics::AgentHello> hello;
  dds::Writer<dds::topics::AgentAction> action;
  dds::Writer<dds::topics::AgentTelemetry> telemetry;
  std::unique_ptr<dds::Reader<dds::topics::StationMap>> map;
  std::unique_ptr<dds::Reader<dds::topics::EpisodeControl>> control;
  std::unique_ptr<dds::Reader<dds::topics::Heatmap>> frame;
  std::unique_ptr<dds::Reader<dds::topics::AgentResult>> result;
};

AgentIdentity identity_of(const AgentOptions& opt) {
  const std::uint64_t incarnation = std::random_device{}() | (static_cast<std::uint64_t>(std::random_device{}()) << 32);
  return {opt.id, opt.policy, incarnation, opt.footprint_radius_cells, opt.speed_cells, !opt.security_dir.empty(),
          opt.checkpoint_every};
}

// ---- The process ----

class Agent final : private SampleSink {
 public:
  Agent(const AgentOptions& opt, const std::atomic<bool>& stop)
      : opt_(opt),
        stop_(stop),
        learner_(opt),
        core_(identity_of(opt), [this](const PolicyRequest& r) { return learner_.make(r); }, Clock::now()),
        goals_(opt.ros2 ? std::make_unique<ros2::GoalBridge>(
                              opt.ros_domain >= 0 ? opt.ros_domain : ros2::ros_domain_from_environment(), opt.id)
                        : nullptr),
        session_(std::make_unique<Session>(opt_, sink())) {
    session_->start_readers(opt_.id, sink());
  }
  ~Agent() override { session_.reset(); }  // first: its callbacks use everything else

  int run() {
    spdlog::info("agent {}: policy {}, domain {}, waiting for the server's map", opt_.id, opt_.policy, opt_.domain);
    std::unique_lock<std::mutex> lock(mutex_);
    app::Heartbeat heartbeat(opt_.heartbeat);
    while (!stop_ && !core_.over()) {
      Outputs out = core_.tick(Clock::now());
      if (!out.empty()) {
        lock.unlock();
        rejoin(std::get<Rejoin>(out.front()).why);
        lock.lock();
        continue;
      }
      heartbeat.beat(core_.status_line());
      over_changed_.wait_for(lock, std::chrono::milliseconds(100));
    }
    if (core_.state() == AgentState::Failed) {
      spdlog::error("agent {}: {}", opt_.id, core_.failure());
      return 1;
    }
    if (core_.over()) return core_.exit_status();
    const Outputs last = core_.stop();
    for (const Output& o : last) learner_.save(std::get<SaveCheckpoint>(o), core_.map().get());  // throws: exit 1
    return core_.exit_status();
  }

 private:
  SampleSink& sink() { return *this; }

  // The core's outputs, in order; the mutex is held. A checkpoint that cannot be written fails the
  // robot.
  void perform(Outputs&& outputs) {
    for (Output& o : outputs) {
      std::visit(
          [&](auto& v) {
            using T = std::decay_t<decltype(v)>;
            if constexpr (std::is_same_v<T, protocol::AgentHello>) {
              write(&Session::hello, v);
            } else if constexpr (std::is_same_v<T, protocol::AgentAction>) {
              write(&Session::action, v);
              publish_goal(v);
            } else if constexpr (std::is_same_v<T, protocol::AgentTelemetry>) {
              learner_.report(v);
              write(&Session::telemetry, v);
            } else if constexpr (std::is_same_v<T, SaveCheckpoint>) {
              save(v);
            }
          },
          o);
    }
    if (core_.over()) over_changed_.notify_all();
  }

  // A sample on one of the session's writers; nothing while the participant is being replaced.
  template <class Topic, class Sample>
  void write(dds::Writer<Topic> Session::*writer, const Sample& sample) {
    if (!session_) return;
    auto m = protocol::to_msg(sample);
    ((*session_).*writer).write(m);
  }

  // --ros2: where the chosen action leads, for ROS 2 (only observes; the robot has acted already).
  void publish_goal(const protocol::AgentAction& a) {
    if (!goals_ || !core_.map() || a.action < 0 || a.action >= sim::kActionCount) return;
    goals_->publish(*core_.map(), core_.position(), static_cast<sim::Action>(a.action), core_.speed_cells());
  }

  void save(const SaveCheckpoint& request) {
    try {
      learner_.save(request, core_.map().get());
    } catch (const std::exception& err) {
      core_.fail(err.what());
    }
  }

  void map(msg::StationMap&& m, const std::string& writer) override {
    std::lock_guard<std::mutex> lock(mutex_);
    perform(core_.on_map(writer, announcement_of(m, opt_.id)));
  }
  void control(msg::EpisodeControl&& c) override {
    std::lock_guard<std::mutex> lock(mutex_);
    perform(core_.on_control(protocol::from_msg(c)));
  }
  void frame(msg::HeatmapFrame&& f) override {
    std::lock_guard<std::mutex> lock(mutex_);
    perform(core_.on_frame(protocol::from_msg(std::move(f))));
  }
  void result(msg::AgentResult&& r) override {
    std::lock_guard<std::mutex> lock(mutex_);
    perform(core_.on_result(protocol::from_msg(r)));
  }
  void participant_lost(const std::string& key) override {
    std::lock_guard<std::mutex> lock(mutex_);
    core_.on_participant_lost(key, Clock::now());
  }

  // A new participant. Fast DDS 2.9 does not always rediscover a peer whose lease expired while
  // the network was cut (measured: never within 15 s after a 4-10 s partition); a new participant
  // is discovered like any late joiner. Main thread only, without the mutex (the old session's
  // listeners may be waiting for it while it is torn down).
  void rejoin(const std::string& why) {
    std::unique_ptr<Session> old;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      old = std::move(session_);
    }
    spdlog::warn("agent {}: {}; rejoining the domain with a new participant", opt_.id, why);
    old.reset();
    auto fresh = std::make_unique<Session>(opt_, sink());
    Session* s = fresh.get();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      session_ = std::move(fresh);
      core_.rejoined(Clock::now());
    }
    s->start_readers(opt_.id, sink());
  }

  AgentOptions opt_;
  const std::atomic<bool>& stop_;
  RobotLearner learner_;
  AgentCore core_;
  std::mutex mutex_;  // guards the core, the learner and session_; the readers' callbacks run on several threads
  std::condition_variable over_changed_;
  std::unique_ptr<ros2::GoalBridge> goals_;  // --ros2: its own participant, on the ROS domain
  std::unique_ptr<Session> session_;
};

}  // namespace

int run_agent(const AgentOptions& options, const std::atomic<bool>& stop) {
  Agent agent(options, stop);
  const int status = agent.run();
  app::exit_within(std::chrono::seconds(10), status);  // the checkpoint is saved; the teardown must not hang
  return status;
}

}  // namespace railsan::agent
