#pragma once
// One DDS participant of a railsan process, its topics, and writers and readers bound to a topic
// (dds/topics.h: its name, type and QoS). Incoming samples are handed to callbacks on Fast DDS's threads; railsan's
// processes push them into an EventQueue and handle them on their main thread.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/ContentFilteredTopic.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <spdlog/spdlog.h>

#include "dds/agent_guard.h"
#include "dds/security.h"
#include "dds/topics.h"

namespace railsan::dds {

namespace fdds = eprosima::fastdds::dds;

// Participant liveliness: a process that dies without saying goodbye is noticed after the lease
// (1.5 s), and a live one is announced every 100 ms, so that 15 announcements in a row must be lost
// before it is taken for dead (a 1e-8 chance at 30% packet loss; with 1 s and 250 ms, 4 in a row,
// which 30% loss did within a few minutes). The profiles in deploy/fastdds/ say the same.
inline constexpr int kLeaseMs = 1500;
// Instances (agents) a keyed reader or writer holds at once. An agent's own readers (the server's
// per-agent readers, an agent's results) are guarded and hold one (dds/agent_guard.h).
inline constexpr int kMaxInstances = 512;
inline constexpr int kAnnounceMs = 100;  // participant announcements (and writer liveliness)

// A Fast DDS duration from milliseconds (its nanosecond field must stay below one second).
inline eprosima::fastrtps::Duration_t duration_ms(int ms) {
  return eprosima::fastrtps::Duration_t(ms / 1000, static_cast<std::uint32_t>(ms % 1000) * 1'000'000u);
}

// The name of a QoS policy id, for the log line of an incompatible writer or reader.
std::string incompatible_policy(fdds::QosPolicyId_t id);

// The id of a participant (its GUID prefix) as text, for logs and ownership checks.
std::string participant_key(const fdds::SampleInfo& info);
std::string participant_key(const eprosima::fastrtps::rtps::GuidPrefix_t& prefix);

class Node;

// A writer of topic T (a dds::topics trait): it writes T's message type only.
template <class T>
class Writer {
 public:
  using Message = typename T::Type;
  // `partition`: publish only to readers of that partition (agent results: "agent/<id>").
  // `depth` > 0: keep that many samples (per instance) instead of the topic's.
  explicit Writer(Node& node, const std::string& partition = {}, int depth = 0);
  bool write(Message& sample) { return writer_->write(&sample); }
  // Waits until every matched reliable reader acknowledged what was written (bounded).
  bool flush(int timeout_ms) {
    return writer_->wait_for_acknowledgments(duration_ms(timeout_ms)) ==
           eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
  }
  std::size_t matched() const;
  fdds::DataWriter* raw() { return writer_; }

 private:
  fdds::DataWriter* writer_ = nullptr;
};

// The guard of a reader of one agent's samples (dds/agent_guard.h): only that agent's id enters,
// and the reader holds one instance.
struct Guarded {
  std::uint32_t agent_id;
  AgentGuard::OnDrop on_drop;  // called on a Fast DDS thread for every refused sample
};

// A reader of topic T (a dds::topics trait).
template <class T>
class Reader : private fdds::DataReaderListener {
 public:
  using Message = typename T::Type;
  using Callback = std::function<void(Message&&, const fdds::SampleInfo&)>;
  Reader(Node& node, Callback on_sample, const std::string& partition = {}, std::optional<Guarded> guarded = std::nullopt);
  ~Reader() override;
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  // What the reader took, and what DDS dropped (guarded readers count their decisions too).
  ReaderCounts counts() const;

 private:
  void on_data_available(fdds::DataReader* reader) override;
  void on_sample_lost(fdds::DataReader*, const fdds::SampleLostStatus& status) override {
    lost_.store(static_cast<std::uint64_t>(status.total_count));
  }
  void on_sample_rejected(fdds::DataReader*, const fdds::SampleRejectedStatus& status) override {
    rejected_.store(status.total_count);
  }
  // A writer that DDS will never match (e.g. a third-party client with the default, infinite
  // liveliness lease) would otherwise be ignored silently.
  void on_requested_incompatible_qos(fdds::DataReader* r, const fdds::RequestedIncompatibleQosStatus& status) override {
    if (status.total_count <= 5) {
      spdlog::warn("DDS: a writer of {} was not matched: its QoS is incompatible with this reader's ({}; docs/dds.md, "
                   "\"Writing a client\")", r->get_topicdescription()->get_name(), incompatible_policy(status.last_policy_id));
    }
  }
  Node& node_;
  std::unique_ptr<AgentGuard> guard_;
  fdds::ContentFilteredTopic* filtered_ = nullptr;
  fdds::DataReader* reader_ = nullptr;
  Callback on_sample_;
  std::string partition_;
  std::atomic<int> active_{0};  // callbacks running now
  std::atomic<bool> closing_{false};
  std::atomic<std::uint64_t> taken_{0}, lost_{0}, rejected_{0};
};

// The process's participant. `on_participant_lost` is called (on a Fast DDS thread) with the key
// of a participant that left or whose lease expired. With `security` enabled the participant
// authenticates, is access-controlled and encrypts (dds/security.h); its files are checked first.
class Node : private fdds::DomainParticipantListener {
 public:
  Node(int domain, const std::string& name, std::function<void(const std::string&)> on_participant_lost = {},
       const Security& security = {});
  ~Node() override;
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;

  fdds::DomainParticipant* participant() { return participant_; }
  // The default publisher and subscriber, or those of a partition (created on first use).
  fdds::Publisher* publisher(const std::string& partition = {});
  fdds::Subscriber* subscriber(const std::string& partition = {});
  // Topic T, created on first use with T's type.
  template <class T>
  fdds::Topic* topic() {
    return topic(T::kName, [] { return fdds::TypeSupport(new typename T::PubSubType()); });
  }
  // A writer and a reader of topic T (Writer<T>, Reader<T>).
  template <class T>
  Writer<T> writer(const std::string& partition = {}, int depth = 0) {
    return Writer<T>(*this, partition, depth);
  }
  template <class T>
  std::unique_ptr<Reader<T>> reader(typename Reader<T>::Callback on_sample, const std::string& partition = {},
                                    std::optional<Guarded> guarded = std::nullopt) {
    return std::make_unique<Reader<T>>(*this, std::move(on_sample), partition, std::move(guarded));
  }
  std::string key() const;
  const Security& security() const { return security_; }

  // The partitions a remote writer was announced with (in discovery, which DDS-Security's access
  // control checked against its permissions); nullopt while it is not (yet) discovered.
  std::optional<std::vector<std::string>> writer_partitions(const eprosima::fastrtps::rtps::GUID_t& writer) const;
  // Called (on a Fast DDS thread) after a remote writer was discovered; at once (on this thread)
  // for each writer discovered before the callback was set (the participant discovers from its
  // creation on, before its owner is ready).
  struct DiscoveredWriter {
    std::string topic;
    std::vector<std::string> partitions;
    std::string owner;  // its participant (participant_key)
  };
  void on_writer_discovered(std::function<void(DiscoveredWriter)> callback);

  // A content-filtered view of `topic` that admits what `guard` admits (one per guarded reader),
  // and its removal once the reader is gone.
  fdds::ContentFilteredTopic* guarded_topic(fdds::Topic* topic, AgentGuard* guard);
  void release_guarded_topic(fdds::ContentFilteredTopic* topic, AgentGuard* guard);

 private:
  fdds::Topic* topic(const char* name, const std::function<fdds::TypeSupport()>& make_type);
  void on_participant_discovery(fdds::DomainParticipant*, eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override;
  void on_publisher_discovery(fdds::DomainParticipant*, eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override;
  Security security_;
  mutable std::mutex writers_mutex_;
  std::map<eprosima::fastrtps::rtps::GUID_t, DiscoveredWriter> writers_;  // remote writers discovered
  std::function<void(DiscoveredWriter)> on_writer_discovered_;
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
  std::map<std::string, fdds::Topic*> topics_;
  std::map<std::string, fdds::Publisher*> partition_publishers_;
  std::map<std::string, fdds::Subscriber*> partition_subscribers_;
  std::map<std::string, fdds::TypeSupport> types_;
  std::function<void(const std::string&)> on_participant_lost_;
  class GuardFactory;
  std::unique_ptr<GuardFactory> guard_factory_;
  std::string guard_class_;
  int guarded_topics_ = 0;
};

// A thread-safe queue of events for a process's main loop.
template <class Event>
class EventQueue {
 public:
  void push(Event e) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      events_.push_back(std::move(e));
    }
    cv_.notify_one();
  }
  // The next event, waiting until `deadline` at most.
  std::optional<Event> pop_until(std::chrono::steady_clock::time_point deadline) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!cv_.wait_until(lock, deadline, [&] { return !events_.empty(); })) return std::nullopt;
    Event e = std::move(events_.front());
    events_.pop_front();
    return e;
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Event> events_;
};

fdds::DataWriterQos writer_qos(const TopicQos& q);
fdds::DataReaderQos reader_qos(const TopicQos& q);

// The partition an agent's messages travel in, both ways: its results from the server, and its
// hello, actions and telemetry to it (DDS-Security permissions grant agent k this one only).
using protocol::agent_partition;
// The server reads every agent's partition.
inline constexpr const char* kAnyAgentPartition = "agent/*";

// Why an entity could not be created: with DDS-Security, most likely the permissions.
std::string refusal(const Node& node, const char* verb, const std::string& topic, const std::string& partition);

template <class T>
Writer<T>::Writer(Node& node, const std::string& partition, int depth) {
  TopicQos q = T::kQos;
  if (depth > 0) q.writer_depth = depth;
  writer_ = node.publisher(partition)->create_datawriter(node.template topic<T>(), writer_qos(q));
  if (!writer_) throw std::runtime_error(refusal(node, "writer", T::kName, partition));
}

template <class T>
std::size_t Writer<T>::matched() const {
  fdds::PublicationMatchedStatus status;
  writer_->get_publication_matched_status(status);
  return static_cast<std::size_t>(status.current_count);
}

template <class T>
Reader<T>::Reader(Node& node, Callback on_sample, const std::string& partition, std::optional<Guarded> guarded)
    : node_(node), on_sample_(std::move(on_sample)), partition_(partition) {
  fdds::Topic* topic = node.template topic<T>();
  fdds::TopicDescription* description = topic;
  fdds::DataReaderQos qos = reader_qos(T::kQos);
  if (guarded) {
    guard_ = std::make_unique<AgentGuard>(guarded->agent_id, std::move(guarded->on_drop));
    filtered_ = node.guarded_topic(topic, guard_.get());
    description = filtered_;
    qos.resource_limits().max_instances = 1;
    qos.resource_limits().max_samples = qos.resource_limits().max_samples_per_instance;
  }
  reader_ = node.subscriber(partition)->create_datareader(description, qos, this);
  if (!reader_) throw std::runtime_error(refusal(node, "reader", T::kName, partition));
}

template <class T>
ReaderCounts Reader<T>::counts() const {
  ReaderCounts c;
  c.taken = taken_.load();
  c.lost = lost_.load();
  c.rejected = rejected_.load();
  if (guard_) {
    c.evaluated = guard_->evaluated();
    c.dropped = guard_->dropped();
  }
  return c;
}

// A callback may be running on a Fast DDS thread when the owner shuts down (e.g. the one that
// delivered "end of run"): stop new ones, wait for it to finish, and only then delete the reader.
template <class T>
Reader<T>::~Reader() {
  if (!reader_) return;
  closing_.store(true);
  reader_->set_listener(nullptr);
  while (active_.load() > 0) std::this_thread::yield();
  node_.subscriber(partition_)->delete_datareader(reader_);
  if (filtered_) node_.release_guarded_topic(filtered_, guard_.get());
}

template <class T>
void Reader<T>::on_data_available(fdds::DataReader* reader) {
  ++active_;
  Message sample;
  fdds::SampleInfo info;
  while (!closing_.load() &&
         reader->take_next_sample(&sample, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    if (!info.valid_data) continue;
    ++taken_;
    on_sample_(std::move(sample), info);
  }
  --active_;
}

}  // namespace railsan::dds
