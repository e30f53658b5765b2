#include "dds/node.h"

#include <algorithm>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/topic/IContentFilterFactory.hpp>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

namespace railsan::dds {
namespace rtps = eprosima::fastrtps::rtps;
using eprosima::fastrtps::Duration_t;

namespace {
// Keyed topics hold one instance per agent: Fast DDS's default limit of 10 instances would silently
// refuse the 11th robot.
void size_for_fleet(fdds::ResourceLimitsQosPolicy& limits, int depth) {
  limits.max_instances = kMaxInstances;
  limits.max_samples_per_instance = depth;
  limits.max_samples = kMaxInstances * depth;
}
}  // namespace

fdds::DataWriterQos writer_qos(const TopicQos& q) {
  fdds::DataWriterQos qos = fdds::DATAWRITER_QOS_DEFAULT;
  size_for_fleet(qos.resource_limits(), q.writer_depth);
  qos.reliability().kind = q.reliable ? fdds::RELIABLE_RELIABILITY_QOS : fdds::BEST_EFFORT_RELIABILITY_QOS;
  qos.durability().kind = q.transient_local ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
  qos.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  qos.history().depth = q.writer_depth;
  qos.liveliness().kind = fdds::AUTOMATIC_LIVELINESS_QOS;
  qos.liveliness().lease_duration = duration_ms(kLeaseMs);
  qos.liveliness().announcement_period = duration_ms(kAnnounceMs);
  // Reliability by periodic heartbeats only (every 100 ms instead of 3 s, so that lost fragments are
  // repaired quickly), not one piggybacked on every sample: that doubled the messages, and the
  // wake-ups, of every lockstep step (8 agents: p50 642 -> 475 us, docs/dds.md).
  qos.reliable_writer_qos().times.heartbeatPeriod = duration_ms(100);
  qos.reliable_writer_qos().disable_heartbeat_piggyback = true;
  return qos;
}

fdds::DataReaderQos reader_qos(const TopicQos& q) {
  fdds::DataReaderQos qos = fdds::DATAREADER_QOS_DEFAULT;
  size_for_fleet(qos.resource_limits(), q.reader_depth);
  qos.reliability().kind = q.reliable ? fdds::RELIABLE_RELIABILITY_QOS : fdds::BEST_EFFORT_RELIABILITY_QOS;
  qos.durability().kind = q.transient_local ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
  qos.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  qos.history().depth = q.reader_depth;
  qos.liveliness().kind = fdds::AUTOMATIC_LIVELINESS_QOS;
  qos.liveliness().lease_duration = duration_ms(kLeaseMs);
  return qos;
}

std::string incompatible_policy(fdds::QosPolicyId_t id) {
  switch (id) {
    case fdds::LIVELINESS_QOS_POLICY_ID:
      return fmt::format("liveliness: a writer must offer AUTOMATIC liveliness with a lease of at most {} ms", kLeaseMs);
    case fdds::RELIABILITY_QOS_POLICY_ID: return "reliability: a writer must be RELIABLE";
    case fdds::DURABILITY_QOS_POLICY_ID: return "durability: a writer must be TRANSIENT_LOCAL on this topic";
    case fdds::DEADLINE_QOS_POLICY_ID: return "deadline";
    case fdds::OWNERSHIP_QOS_POLICY_ID: return "ownership";
    case fdds::DATAREPRESENTATION_QOS_POLICY_ID: return "data representation";
    default: return fmt::format("policy id {}", static_cast<int>(id));
  }
}

std::string participant_key(const rtps::GuidPrefix_t& prefix) {
  std::string s;
  for (auto b : prefix.value) s += fmt::format("{:02x}", static_cast<unsigned>(b));
  return s;
}

std::string participant_key(const fdds::SampleInfo& info) {
  return participant_key(rtps::iHandle2GUID(info.publication_handle).guidPrefix);
}

// Hands each guarded topic its AgentGuard: the filter expression is the guard's number. The class
// name carries this participant's key, so that no remote participant has a factory of that name:
// the guard always runs here, on the reader's side, never in a writer that someone else built.
class Node::GuardFactory : public fdds::IContentFilterFactory {
 public:
  explicit GuardFactory(Node& node) : node_(node) {}
  ReturnCode_t create_content_filter(const char*, const char*, const fdds::TopicDataType*, const char* expression,
                                     const ParameterSeq&, fdds::IContentFilter*& filter) override {
    std::lock_guard<std::mutex> lock(node_.writers_mutex_);
    auto it = pending_.find(expression ? expression : "");
    if (it == pending_.end()) return ReturnCode_t::RETCODE_BAD_PARAMETER;
    filter = it->second;
    return ReturnCode_t::RETCODE_OK;
  }
  ReturnCode_t delete_content_filter(const char*, fdds::IContentFilter*) override {
    return ReturnCode_t::RETCODE_OK;  // the guards belong to their readers
  }
  std::map<std::string, AgentGuard*> pending_;  // under node_.writers_mutex_

 private:
  using ReturnCode_t = eprosima::fastrtps::types::ReturnCode_t;
  Node& node_;
};

fdds::ContentFilteredTopic* Node::guarded_topic(fdds::Topic* related, AgentGuard* guard) {
  const std::string topic_name = related->get_name();
  if (!guard_factory_) {
    guard_factory_ = std::make_unique<GuardFactory>(*this);
    guard_class_ = "RAILSAN_AGENT_GUARD_" + key();
    if (participant_->register_content_filter_factory(guard_class_.c_str(), guard_factory_.get()) !=
        eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("cannot register the agent guard's content filter factory");
    }
  }
  const std::string expression = fmt::format("guard {}", guarded_topics_++);
  {
    std::lock_guard<std::mutex> lock(writers_mutex_);
    guard_factory_->pending_[expression] = guard;
  }
  fdds::ContentFilteredTopic* t = participant_->create_contentfilteredtopic(
      fmt::format("{}/{}", topic_name, expression), related, expression, {}, guard_class_.c_str());
  if (!t) throw std::runtime_error("cannot create the guarded view of DDS topic " + topic_name);
  return t;
}

void Node::release_guarded_topic(fdds::ContentFilteredTopic* t, AgentGuard* guard) {
  participant_->delete_contentfilteredtopic(t);
  std::lock_guard<std::mutex> lock(writers_mutex_);
  for (auto it = guard_factory_->pending_.begin(); it != guard_factory_->pending_.end();) {
    it = it->second == guard ? guard_factory_->pending_.erase(it) : std::next(it);
  }
}

std::string refusal(const Node& node, const char* verb, const std::string& topic, const std::string& partition) {
  const std::string where = partition.empty() ? "" : fmt::format(" in partition {}", partition);
  if (!node.security().enabled()) return fmt::format("cannot create a DDS {} for {}{}", verb, topic, where);
  return fmt::format("cannot create a DDS {} for {}{}: the permissions of identity {} ({}/{}/permissions.p7s) do not "
                     "allow it", verb, topic, where, node.security().identity, node.security().dir, node.security().identity);
}

Node::Node(int domain, const std::string& name, std::function<void(const std::string&)> on_participant_lost,
           const Security& security)
    : security_(security), on_participant_lost_(std::move(on_participant_lost)) {
  check_security_files(security_);

  auto* factory = fdds::DomainParticipantFactory::get_instance();
  // The XML profiles (FASTRTPS_DEFAULT_PROFILES_FILE) are read by load_profiles(); without this call
  // get_default_participant_qos() returns the built-in default, and the profile was never applied
  // (found by the container fault tests: with udp.xml a process still made shared-memory segments,
  // and with the discovery profile it never talked to the Discovery Server).
  factory->load_profiles();
  // Start from the default QoS, which an XML profile (FASTRTPS_DEFAULT_PROFILES_FILE, deploy/fastdds/)
  // may have set; shorten the 20 s lease unless the profile chose its own.
  fdds::DomainParticipantQos qos = factory->get_default_participant_qos();
  auto& discovery = qos.wire_protocol().builtin.discovery_config;
  if (discovery.leaseDuration == Duration_t(20, 0)) {
    discovery.leaseDuration = duration_ms(kLeaseMs);
    discovery.leaseDuration_announcementperiod = duration_ms(kAnnounceMs);
  }
  qos.name(name);
  apply_security(security_, qos);
  fdds::StatusMask mask = fdds::StatusMask::none();
  participant_ = factory->create_participant(domain, qos, this, mask);
  if (!participant_ && security_.enabled()) {
    throw std::runtime_error(fmt::format("cannot create a secure DDS participant on domain {} as identity {} of {}: Fast "
                                         "DDS refused its security files (its reason is logged above)",
                                         domain, security_.identity, security_.dir));
  }
  if (!participant_) throw std::runtime_error(fmt::format("cannot create a DDS participant on domain {}", domain));
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (!publisher_ || !subscriber_) throw std::runtime_error("cannot create a DDS publisher or subscriber");
}

Node::~Node() {
  if (!participant_) return;
  participant_->set_listener(nullptr);
  participant_->delete_contained_entities();
  if (guard_factory_) participant_->unregister_content_filter_factory(guard_class_.c_str());
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

fdds::Topic* Node::topic(const char* name, const std::function<fdds::TypeSupport()>& make_type) {
  if (auto it = topics_.find(name); it != topics_.end()) return it->second;
  fdds::TypeSupport type = make_type();
  type.register_type(participant_);
  fdds::Topic* t = participant_->create_topic(name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  if (!t) throw std::runtime_error(std::string("cannot create DDS topic ") + name);
  types_.emplace(name, type);
  topics_.emplace(name, t);
  return t;
}

fdds::Publisher* Node::publisher(const std::string& partition) {
  if (partition.empty()) return publisher_;
  if (auto it = partition_publishers_.find(partition); it != partition_publishers_.end()) return it->second;
  fdds::PublisherQos qos = fdds::PUBLISHER_QOS_DEFAULT;
  qos.partition().push_back(partition.c_str());
  fdds::Publisher* p = participant_->create_publisher(qos);
  if (!p) throw std::runtime_error("cannot create a DDS publisher for partition " + partition);
  partition_publishers_.emplace(partition, p);
  return p;
}

fdds::Subscriber* Node::subscriber(const std::string& partition) {
  if (partition.empty()) return subscriber_;
  if (auto it = partition_subscribers_.find(partition); it != partition_subscribers_.end()) return it->second;
  fdds::SubscriberQos qos = fdds::SUBSCRIBER_QOS_DEFAULT;
  qos.partition().push_back(partition.c_str());
  fdds::Subscriber* s = participant_->create_subscriber(qos);
  if (!s) throw std::runtime_error("cannot create a DDS subscriber for partition " + partition);
  partition_subscribers_.emplace(partition, s);
  return s;
}

std::string Node::key() const { return participant_key(participant_->guid().guidPrefix); }

std::optional<std::vector<std::string>> Node::writer_partitions(const rtps::GUID_t& writer) const {
  std::lock_guard<std::mutex> lock(writers_mutex_);
  auto it = writers_.find(writer);
  if (it == writers_.end()) return std::nullopt;
  return it->second.partitions;
}

void Node::on_writer_discovered(std::function<void(DiscoveredWriter)> callback) {
  std::vector<DiscoveredWriter> known;
  {
    std::lock_guard<std::mutex> lock(writers_mutex_);
    on_writer_discovered_ = callback;
    for (const auto& [guid, w] : writers_) known.push_back(w);
  }
  if (callback)
    for (DiscoveredWriter& w : known) callback(std::move(w));
}

void Node::on_publisher_discovery(fdds::DomainParticipant*, rtps::WriterDiscoveryInfo&& info) {
  using Status = rtps::WriterDiscoveryInfo::DISCOVERY_STATUS;
  std::function<void(DiscoveredWriter)> callback;
  DiscoveredWriter seen;
  {
    std::lock_guard<std::mutex> lock(writers_mutex_);
    const rtps::GUID_t guid = info.info.guid();
    if (info.status == Status::REMOVED_WRITER) {
      writers_.erase(guid);
      return;
    }
    std::vector<std::string> names;
    for (const std::string& n : info.info.m_qos.m_partition.names()) names.push_back(n);
    seen = {info.info.topicName().to_string(), std::move(names), participant_key(guid.guidPrefix)};
    writers_[guid] = seen;
    callback = on_writer_discovered_;
  }
  if (callback) callback(std::move(seen));
}

void Node::on_participant_discovery(fdds::DomainParticipant*, rtps::ParticipantDiscoveryInfo&& info) {
  using Status = rtps::ParticipantDiscoveryInfo::DISCOVERY_STATUS;
  if (info.status == Status::REMOVED_PARTICIPANT || info.status == Status::DROPPED_PARTICIPANT) {
    if (on_participant_lost_) on_participant_lost_(participant_key(info.info.m_guid.guidPrefix));
  }
}

}  // namespace railsan::dds
