// railsan-server's DDS side: the participant, its writers and readers, and the event queue that
// hands what arrives to the ServerCore (server_core.h) on the main thread. Nothing here decides
// anything about the run.
#include "server_app.h"

#include <deque>
#include <map>
#include <memory>
#include <random>
#include <variant>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "agent_readers.h"
#include "dds/node.h"
#include "protocol/codec.h"
#include "protocol/wire.h"
#include "ros2/server_bridge.h"
#include "server_core.h"

namespace railsan::server {
namespace {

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
  protocol::AgentTelemetry t;
  std::string owner;
};
using Event = std::variant<HelloEvent, LostEvent, StepComplete, TelemetryEvent, WriterSeen>;

std::uint32_t fresh_run_id() {
  std::random_device rd;
  std::uint32_t id = 0;
  while (id == 0) id = rd();
  return id;
}

// Every sample a reader saw, and what became of it (docs/run-folder.md).
nlohmann::json counts_json(const dds::ReaderCounts& c) {
  nlohmann::json dropped = nlohmann::json::object();
  for (int k = 0; k < dds::kGuardDropKinds; ++k) {
    dropped[dds::name_of(static_cast<dds::GuardDrop>(k))] = c.dropped[static_cast<std::size_t>(k)];
  }
  return {{"evaluated", c.evaluated}, {"refused", dropped}, {"taken", c.taken}, {"lost", c.lost},
          {"rejected_by_limits", c.rejected}};
}

class Server final : public ServerPort {
 public:
  Server(const ServerOptions& opt, const std::atomic<bool>& stop)
      : core_(opt, stop, fresh_run_id()),
        keep_samples_(opt.keep_samples),
        node_(opt.domain, "railsan-server", [this](const std::string& owner) { events_.push(LostEvent{owner}); },
              dds::Security{opt.security_dir, "server"}),
        map_writer_(node_),
        frame_writer_(node_, {}, opt.keep_samples),
        control_writer_(node_),
        status_writer_(node_),
        // The agents write in their own partitions (agent/<id>); the server reads each agent's
        // with readers of its own (agent_readers.h). Actions are offered right on the listener
        // thread, and the main thread is woken once per step, when the last one arrives: one
        // wake-up instead of one per agent.
        agent_readers_(node_, AgentReaders::Callbacks{
            [this](msg::AgentHello&& h, const dds::fdds::SampleInfo& info) {
              events_.push(HelloEvent{Hello{protocol::from_msg(h), dds::participant_key(info)},
                                      info.sample_identity.writer_guid()});
            },
            [this](msg::AgentAction&& a, const dds::fdds::SampleInfo& info) {
              if (core_.on_action(ActionSample{protocol::from_msg(a), dds::participant_key(info)})) {
                events_.push(StepComplete{});
              }
            },
            [this](msg::AgentTelemetry&& t, const dds::fdds::SampleInfo& info) {
              events_.push(TelemetryEvent{protocol::from_msg(t), dds::participant_key(info)});
            },
            [this](const char* topic, dds::GuardDrop d, std::uint32_t id) {
              core_.on_guard_drop(topic, std::string_view(topic) == dds::topics::AgentTelemetry::kName, d, id);
            }}) {
    node_.on_writer_discovered([this](dds::Node::DiscoveredWriter w) { events_.push(WriterSeen{std::move(w)}); });
    if (opt.ros2) {
      ros2_ = std::make_unique<ros2::ServerBridge>(
          opt.ros_domain >= 0 ? opt.ros_domain : ros2::ros_domain_from_environment(), opt.map_path);
    }
    if (opt.crowd == CrowdKind::wifi) {
      clusters_reader_ = node_.reader<dds::topics::Clusters>(
          [this](msg::ClusterObservation&& o, const auto&) { core_.on_clusters(protocol::from_msg(o)); });
    }
  }

  int run() { return core_.run(*this); }

  // ---- ServerPort ----
  void handle_next_event(Clock::time_point until) override {
    if (auto e = events_.pop_until(until)) handle(*e);
  }
  void publish_map(const sim::StationMap& map, std::uint32_t run_id) override {
    msg::StationMap m = protocol::to_msg(map, run_id);
    map_writer_.write(m);
    if (ros2_) ros2_->publish_map(map);
  }
  void publish_frame(protocol::HeatmapFrame frame) override {
    if (ros2_) ros2_->publish_step(frame.priority_q, frame.robots);
    msg::HeatmapFrame m = protocol::to_msg(std::move(frame));
    frame_writer_.write(m);
  }
  void publish_result(const protocol::AgentResult& result) override {
    msg::AgentResult m = protocol::to_msg(result);
    result_writer(result.agent_id).write(m);
  }
  void publish_control(const protocol::EpisodeControl& control) override {
    msg::EpisodeControl m = protocol::to_msg(control);
    control_writer_.write(m);
  }
  void publish_status(const protocol::ServerStatus& status) override {
    msg::ServerStatus m = protocol::to_msg(status);
    status_writer_.write(m);
  }
  void agent_joined(std::uint32_t agent_id) override { result_writer(agent_id); }
  void flush_writes(int timeout_ms) override {
    frame_writer_.flush(timeout_ms);  // a matched observer still repairing its frames gets them
    control_writer_.flush(timeout_ms);
    status_writer_.flush(timeout_ms);
  }
  nlohmann::json transport_counts() const override {
    return {{"agent_hello", counts_json(agent_readers_.counts(dds::topics::AgentHello::kName))},
            {"agent_action", counts_json(agent_readers_.counts(dds::topics::AgentAction::kName))},
            {"agent_telemetry", counts_json(agent_readers_.counts(dds::topics::AgentTelemetry::kName))},
            {"agent_reader_sets", agent_readers_.open_sets()}};
  }

 private:
  // Main thread. The core's locks cover its own state only, never a DDS call: a Fast DDS listener
  // thread may be waiting for them.
  void handle(const Event& event) {
    if (const auto* h = std::get_if<HelloEvent>(&event)) {
      on_hello(*h);
    } else if (const auto* w = std::get_if<WriterSeen>(&event)) {
      on_writer_seen(w->writer);
    } else if (const auto* t = std::get_if<TelemetryEvent>(&event)) {
      core_.on_telemetry(t->t, t->owner);
    } else if (const auto* l = std::get_if<LostEvent>(&event)) {
      const std::set<std::uint32_t> fleet = core_.on_participant_lost(l->owner);
      // Not under the core's lock: closing a reader waits for its callbacks, which may wait for it.
      agent_readers_.participant_lost(l->owner, [&](std::uint32_t id) { return fleet.count(id) > 0; });
    }
  }

  void on_writer_seen(const dds::Node::DiscoveredWriter& w) {
    core_.on_participant_seen(w.owner);
    if (auto refused = agent_readers_.writer_seen(w)) {
      core_.reject(*refused == AgentReaders::Refusal::kParticipantLimit ? Rejection::kParticipantLimit
                                                                        : Rejection::kReaderLimit,
                   fmt::format("a {} writer of participant {} in partitions [{}]", w.topic, w.owner,
                               protocol::printable(fmt::format("{}", fmt::join(w.partitions, ",")))));
    }
    std::deque<HelloEvent> pending;
    pending.swap(pending_hellos_);
    for (const HelloEvent& p : pending) on_hello(p);
  }

  // The core decides a hello by the partitions its writer was announced in; until discovery has
  // reached us, it waits here.
  void on_hello(const HelloEvent& h) {
    const std::optional<std::vector<std::string>> partitions = node_.writer_partitions(h.writer);
    if (!partitions) {
      if (pending_hellos_.size() >= kMaxPendingHellos) pending_hellos_.pop_front();
      pending_hellos_.push_back(h);
      return;
    }
    core_.on_hello(h.hello, *partitions);
  }

  // Each agent's results go to its own partition (created when it first joins).
  dds::Writer<dds::topics::AgentResult>& result_writer(std::uint32_t agent_id) {
    auto& w = result_writers_[agent_id];
    if (!w) {
      w = std::make_unique<dds::Writer<dds::topics::AgentResult>>(node_, dds::agent_partition(agent_id),
                                                          keep_samples_);
    }
    return *w;
  }

  ServerCore core_;
  int keep_samples_;
  static constexpr std::size_t kMaxPendingHellos = 1024;
  std::deque<HelloEvent> pending_hellos_;  // main thread: hellos whose writer is not yet discovered
  dds::EventQueue<Event> events_;
  // DDS entities last: destroyed first, before the state their callbacks touch.
  dds::Node node_;
  dds::Writer<dds::topics::StationMap> map_writer_;
  dds::Writer<dds::topics::Heatmap> frame_writer_;
  std::map<std::uint32_t, std::unique_ptr<dds::Writer<dds::topics::AgentResult>>> result_writers_;  // one per agent partition
  dds::Writer<dds::topics::EpisodeControl> control_writer_;
  dds::Writer<dds::topics::ServerStatus> status_writer_;  // observers only (railsan-dashboard)
  std::unique_ptr<dds::Reader<dds::topics::Clusters>> clusters_reader_;  // --crowd wifi
  AgentReaders agent_readers_;
  std::unique_ptr<ros2::ServerBridge> ros2_;  // --ros2: its own participant, on the ROS domain
};

}  // namespace

int run_server(const ServerOptions& options, const std::atomic<bool>& stop) {
  Server server(options, stop);
  const int status = server.run();
  app::exit_within(std::chrono::seconds(10), status);  // everything is written; the teardown must not hang
  return status;
}

}  // namespace railsan::server
