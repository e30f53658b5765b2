// railsan-rogue: a hostile DDS participant, built the way an outsider would build one: the types
// that fastddsgen makes of idl/railsan.idl, Fast DDS's own API, and QoS chosen from docs/dds.md's
// table, not railsan's helpers (nothing of common/dds but the generated types). The rogue suite
// (tests/rogue_test.cpp) runs it against real servers and agents.
//
// Attacks:
//   instances  write one sample for each of --ids distinct agent ids (keyed-reader exhaustion)
//   flood      write --count samples for each id, as fast as the writer takes them
//   text       hellos whose policy string is --text (injection into the run folder and logs)
// Each writes on --topic (hello, action, telemetry, result) in --partition: a name, "own" (one
// writer per id, in that id's partition agent/<id>), or "*". The participant stays up for --hold
// seconds afterwards, keeping every instance alive. It prints one JSON line of what it wrote.
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/flowcontrol/FlowControllerDescriptor.hpp>

#include "railsanPubSubTypes.h"

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::Duration_t;
using eprosima::fastrtps::types::ReturnCode_t;
using namespace railsan::msg;

namespace {

volatile sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

struct Options {
  int domain = 0;
  std::string attack = "instances";
  std::string topic = "action";
  std::uint32_t first_id = 1000;
  std::uint32_t ids = 600;
  int count = 1;
  std::string partition = "own";
  std::string text = "greedy";
  double hold_s = 5;
  double wait_map_s = 20;
  int participants = 1;
  std::string security_dir;
  std::string identity;
  bool valid = false;  // hellos that a server would accept (else with a wrong map hash)
};

// QoS from docs/dds.md: reliable, transient-local where the table says so, and the automatic
// liveliness lease the server's readers require.
// A flood keeps everything it writes (KEEP_ALL), so that every sample it counts reaches the
// reader and the server's accounting can be checked against it.
fdds::DataWriterQos writer_qos(bool transient_local, int depth, bool keep_all) {
  fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
  q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  q.reliability().max_blocking_time = Duration_t(5, 0);
  // A flood repairs what the reader could not take yet at once, not at Fast DDS's 3 s heartbeat.
  q.reliable_writer_qos().times.heartbeatPeriod = Duration_t(0, 20'000'000);
  q.durability().kind = transient_local ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
  q.history().kind = keep_all ? fdds::KEEP_ALL_HISTORY_QOS : fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = depth;
  q.resource_limits().max_instances = 100000;
  q.resource_limits().max_samples_per_instance = keep_all ? 200000 : depth;
  q.resource_limits().max_samples = keep_all ? 200000 : 100000 * depth;
  q.liveliness().kind = fdds::AUTOMATIC_LIVELINESS_QOS;
  q.liveliness().lease_duration = Duration_t(1, 0);
  q.liveliness().announcement_period = Duration_t(0, 200'000'000);
  return q;
}

// The station map, to forge samples of the current run.
class MapListener : public fdds::DataReaderListener {
 public:
  void on_data_available(fdds::DataReader* r) override {
    StationMap m;
    fdds::SampleInfo info;
    while (r->take_next_sample(&m, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      std::lock_guard<std::mutex> lock(mutex_);
      map_ = m;
    }
  }
  std::optional<StationMap> map() {
    std::lock_guard<std::mutex> lock(mutex_);
    return map_;
  }

 private:
  std::mutex mutex_;
  std::optional<StationMap> map_;
};

constexpr const char* kPaced = "rogue_paced";

class Rogue {
 public:
  explicit Rogue(const Options& o) : o_(o) {
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    factory->load_profiles();  // FASTRTPS_DEFAULT_PROFILES_FILE, as docs/dds.md tells a client
    fdds::DomainParticipantQos pq = factory->get_default_participant_qos();
    pq.name("rogue");
    if (!o.security_dir.empty()) {
      const std::string d = "file://" + o.security_dir + "/", me = d + o.identity + "/";
      auto& p = pq.properties().properties();
      p.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
      p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_ca", d + "identity_ca.pem");
      p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_certificate", me + "cert.pem");
      p.emplace_back("dds.sec.auth.builtin.PKI-DH.private_key", me + "key.pem");
      p.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
      p.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions_ca", d + "permissions_ca.pem");
      p.emplace_back("dds.sec.access.builtin.Access-Permissions.governance", d + "governance.p7s");
      p.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions", me + "permissions.p7s");
      p.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
      // Secured writes go out through a flow controller of 16 KB per 2 ms. Without it, the
      // repairs of a flood of small secured samples were grouped into one RTPS message filled to
      // its maximum, and Fast DDS 2.9.1 itself aborted the rogue (add_statistics_submessage's
      // assertion that the statistics submessage still fits), on a loaded host every time.
      auto paced = std::make_shared<eprosima::fastdds::rtps::FlowControllerDescriptor>();
      paced->name = kPaced;
      paced->max_bytes_per_period = 16 * 1024;
      paced->period_ms = 2;
      pq.flow_controllers().push_back(paced);
    }
    participant_ = factory->create_participant(o.domain, pq);
    if (!participant_) throw std::runtime_error("rogue: cannot create a participant");
    map_type_ = fdds::TypeSupport(new StationMapPubSubType());
    map_type_.register_type(participant_);
    auto* map_topic = participant_->create_topic("railsan/station_map", map_type_.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    fdds::DataReaderQos rq = fdds::DATAREADER_QOS_DEFAULT;
    rq.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    rq.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
    subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    map_reader_ = subscriber_->create_datareader(map_topic, rq, &map_listener_);
  }
  ~Rogue() {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }

  std::optional<StationMap> wait_for_map() {
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(static_cast<int>(o_.wait_map_s * 1000));
    while (std::chrono::steady_clock::now() < until) {
      if (auto m = map_listener_.map()) return m;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return std::nullopt;
  }

  // A writer of `topic` in `partition` (one per partition).
  fdds::DataWriter* writer(const std::string& partition) {
    if (auto it = writers_.find(partition); it != writers_.end()) return it->second;
    if (!type_.get()) {
      const auto [name, tl, depth] = topic_spec();
      if (o_.topic == "hello") type_ = fdds::TypeSupport(new AgentHelloPubSubType());
      else if (o_.topic == "action") type_ = fdds::TypeSupport(new AgentActionPubSubType());
      else if (o_.topic == "telemetry") type_ = fdds::TypeSupport(new AgentTelemetryPubSubType());
      else type_ = fdds::TypeSupport(new AgentResultPubSubType());
      type_.register_type(participant_);
      topic_ = participant_->create_topic(name, type_.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    }
    fdds::PublisherQos pq = fdds::PUBLISHER_QOS_DEFAULT;
    if (!partition.empty()) pq.partition().push_back(partition.c_str());
    auto* pub = participant_->create_publisher(pq);
    const auto [name, tl, depth] = topic_spec();
    fdds::DataWriterQos wq = writer_qos(tl, depth, o_.attack == "flood");
    if (!o_.security_dir.empty()) {
      wq.publish_mode().kind = fdds::ASYNCHRONOUS_PUBLISH_MODE;
      wq.publish_mode().flow_controller_name = kPaced;
    }
    auto* w = pub ? pub->create_datawriter(topic_, wq) : nullptr;
    if (!w) throw std::runtime_error("rogue: cannot create a writer of " + name + " in partition " + partition);
    writers_[partition] = w;
    return w;
  }

  std::tuple<std::string, bool, int> topic_spec() const {
    if (o_.topic == "hello") return {"railsan/agent_hello", true, 1};
    if (o_.topic == "action") return {"railsan/agent_action", true, 1};
    if (o_.topic == "telemetry") return {"railsan/agent_telemetry", false, 16};
    if (o_.topic == "result") return {"railsan/agent_result", true, 1};
    throw std::invalid_argument("--topic: expected hello, action, telemetry or result");
  }

  // Waits until every matched reader acknowledged everything written (a flood's samples have then
  // all reached the server); false on timeout. With `until_matched`, each writer first waits for a
  // matched reader (up to --wait-map): a writer nobody has matched yet has nothing to wait for, and
  // its samples (a flood keeps them all) would reach the server only after the rogue said they had.
  bool flush(double timeout_s, bool until_matched) {
    bool all = true;
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(static_cast<int>(o_.wait_map_s * 1000));
    for (auto& [p, w] : writers_) {
      fdds::PublicationMatchedStatus st;
      while (until_matched && (w->get_publication_matched_status(st), st.current_count == 0) &&
             std::chrono::steady_clock::now() < until) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      if (until_matched && st.current_count == 0) all = false;
      all = w->wait_for_acknowledgments(Duration_t(timeout_s)) == ReturnCode_t::RETCODE_OK && all;
    }
    return all;
  }

  std::string partition_of(std::uint32_t id) const {
    if (o_.partition == "own") return "agent/" + std::to_string(id);
    return o_.partition == "none" ? std::string() : o_.partition;
  }

  std::uint64_t write(std::uint32_t id, const StationMap& m, int n) {
    fdds::DataWriter* w = writer(partition_of(id));
    if (o_.topic == "hello") {
      AgentHello h;
      h.agent_id(id);
      h.protocol(m.protocol());
      h.incarnation(0x5eed0000u + id);
      h.policy(o_.text);
      h.run_id(m.run_id());
      h.map_rows(m.rows());
      h.map_cols(m.cols());
      h.map_hash(o_.valid ? m.map_hash() : m.map_hash() ^ 1);
      h.footprint_radius_cells(-1);
      h.speed_cells(1);
      return w->write(&h) ? 1 : 0;
    }
    if (o_.topic == "action") {
      AgentAction a;
      a.agent_id(id);
      a.run_id(m.run_id());
      a.episode(1);
      a.step(static_cast<std::uint32_t>(n));
      a.action(2);
      return w->write(&a) ? 1 : 0;
    }
    if (o_.topic == "telemetry") {
      AgentTelemetry t;
      t.agent_id(id);
      t.run_id(m.run_id());
      t.episode(1);
      t.episode_return(1e9);
      return w->write(&t) ? 1 : 0;
    }
    AgentResult r;
    r.agent_id(id);
    r.run_id(m.run_id());
    r.episode(1);
    r.step(static_cast<std::uint32_t>(n));
    return w->write(&r) ? 1 : 0;
  }

 private:
  Options o_;
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
  fdds::TypeSupport map_type_;
  fdds::DataReader* map_reader_ = nullptr;
  MapListener map_listener_;
  fdds::TypeSupport type_;
  fdds::Topic* topic_ = nullptr;
  std::map<std::string, fdds::DataWriter*> writers_;
};

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"railsan-rogue: a hostile DDS participant for the rogue suite (tests/rogue_test.cpp)"};
  app.add_option("--domain", o.domain, "DDS domain")->required();
  app.add_option("--attack", o.attack, "instances | flood | text")->check(CLI::IsMember({"instances", "flood", "text"}));
  app.add_option("--topic", o.topic, "hello | action | telemetry | result")
      ->check(CLI::IsMember({"hello", "action", "telemetry", "result"}));
  app.add_option("--first-id", o.first_id, "first agent id written");
  app.add_option("--ids", o.ids, "distinct agent ids written");
  app.add_option("--count", o.count, "samples per id (flood)");
  app.add_option("--partition", o.partition, "writer partition: a name, own (agent/<id>), none or *");
  app.add_option("--text", o.text, "the hello's policy string");
  app.add_option("--hold", o.hold_s, "seconds to stay up after writing");
  app.add_option("--wait-map", o.wait_map_s, "seconds to wait for the station map");
  app.add_option("--participants", o.participants, "participants, each writing all ids")->check(CLI::Range(1, 64));
  app.add_option("--security", o.security_dir, "DDS-Security folder (deploy/security/make-pki.sh)");
  app.add_option("--identity", o.identity, "identity in that folder (e.g. agent-1)");
  app.add_flag("--valid", o.valid, "hellos with the server's real map hash (a server takes them; else wrong_map)");
  CLI11_PARSE(app, argc, argv);
  signal(SIGTERM, on_signal);
  signal(SIGINT, on_signal);
  try {
    std::vector<std::unique_ptr<Rogue>> rogues;
    for (int p = 0; p < o.participants; ++p) rogues.push_back(std::make_unique<Rogue>(o));
    const auto m = rogues.front()->wait_for_map();
    if (!m) {
      std::fprintf(stderr, "rogue: no station map on domain %d within %.0f s\n", o.domain, o.wait_map_s);
      return 3;
    }
    std::uint64_t written = 0;
    const int per_id = o.attack == "flood" ? o.count : 1;
    for (auto& r : rogues)
      for (std::uint32_t k = 0; k < o.ids; ++k)
        for (int n = 0; n < per_id; ++n) written += r->write(o.first_id + k, *m, n);
    bool acked = true;
    for (auto& r : rogues) acked = r->flush(100, o.attack == "flood") && acked;
    std::printf("{\"written\": %llu, \"acknowledged\": %s, \"participants\": %d, \"ids\": %u}\n",
                static_cast<unsigned long long>(written), acked ? "true" : "false", o.participants, o.ids);
    std::fflush(stdout);
    // Hold (instances alive) until the time is up or a signal asks to leave; then leave cleanly,
    // so that no shared-memory segment is left behind.
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(static_cast<int>(o.hold_s * 1000));
    while (!g_stop && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
