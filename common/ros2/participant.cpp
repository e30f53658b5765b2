#include "ros2/participant.h"

#include <cstdlib>
#include <cstring>
#include <stdexcept>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

namespace railsan::ros2 {
namespace {

using ReturnCode = eprosima::fastrtps::types::ReturnCode_t;

fdds::DataWriterQos ros_writer_qos(RosQos q) {
  fdds::DataWriterQos qos;  // Fast DDS's built-in defaults, not a profile's
  qos.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  qos.durability().kind = q.transient_local ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
  qos.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  qos.history().depth = q.depth;
  // As rmw_fastrtps: samples of unbounded types grow their buffers instead of being refused.
  qos.endpoint().history_memory_policy = eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
  return qos;
}

// The participant of a ROS 2 node: Fast DDS's built-in default (UDPv4 and shared memory, multicast
// discovery), not the profile of FASTRTPS_DEFAULT_PROFILES_FILE that railsan's own participant
// uses, and rmw_fastrtps's user data (Humble): the node's security enclave.
fdds::DomainParticipantQos ros_participant_qos(const std::string& name) {
  fdds::DomainParticipantQos qos;
  qos.name(name);
  const std::string enclave = "enclave=/;";
  qos.user_data().data_vec(std::vector<eprosima::fastrtps::rtps::octet>(enclave.begin(), enclave.end()));
  return qos;
}

}  // namespace

int ros_domain_from_environment() {
  const char* text = std::getenv("ROS_DOMAIN_ID");
  if (!text || !*text) return 0;
  char* end = nullptr;
  const long d = std::strtol(text, &end, 10);
  if (*end != '\0' || d < 0 || d > 232) {
    spdlog::warn("ROS_DOMAIN_ID={} is not a domain id from 0 to 232; the ROS 2 bridge uses domain 0", text);
    return 0;
  }
  return static_cast<int>(d);
}

rmw_dds_common::msg::dds_::Gid_ gid_of(const eprosima::fastrtps::rtps::GUID_t& guid) {
  rmw_dds_common::msg::dds_::Gid_ gid;
  gid.data().fill(0);
  std::memcpy(gid.data().data(), guid.guidPrefix.value, guid.guidPrefix.size);
  std::memcpy(gid.data().data() + guid.guidPrefix.size, guid.entityId.value, guid.entityId.size);
  return gid;
}

Participant::Participant(int ros_domain, std::string node_name) : domain_(ros_domain), node_name_(std::move(node_name)) {
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  participant_ = factory->create_participant(ros_domain, ros_participant_qos(node_name_), nullptr,
                                             fdds::StatusMask::none());
  if (!participant_) throw std::runtime_error(fmt::format("cannot create the ROS 2 participant on ROS domain {}", ros_domain));
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  if (!publisher_) throw std::runtime_error("cannot create the ROS 2 bridge's DDS publisher");
  fdds::Topic* graph = topic(topics::kDiscoveryInfoTopic, [] {
    return fdds::TypeSupport(new rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_PubSubType());
  });
  graph_writer_ = publisher_->create_datawriter(graph, ros_writer_qos(topics::kDiscoveryInfoQos));
  if (!graph_writer_) throw std::runtime_error("cannot create the ROS 2 bridge's ros_discovery_info writer");
  announce_graph();
}

Participant::~Participant() {
  if (!participant_) return;
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

fdds::Topic* Participant::topic(const std::string& dds_name, const std::function<fdds::TypeSupport()>& make_type) {
  for (const auto& [name, t] : topics_) {
    if (name == dds_name) return t;
  }
  fdds::TypeSupport type = make_type();
  type.register_type(participant_);
  fdds::Topic* t = participant_->create_topic(dds_name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  if (!t) throw std::runtime_error("cannot create the ROS 2 bridge's DDS topic " + dds_name);
  topics_.emplace_back(dds_name, t);
  return t;
}

fdds::DataWriter* Participant::make_writer(const std::string& ros_name,
                                           const std::function<fdds::TypeSupport()>& make_type, RosQos qos) {
  fdds::DataWriter* w = publisher_->create_datawriter(topic(dds_topic(ros_name), make_type), ros_writer_qos(qos));
  if (!w) throw std::runtime_error("cannot create the ROS 2 bridge's writer of " + ros_name);
  node_writers_.push_back(w);
  announce_graph();
  return w;
}

// What rmw_fastrtps publishes whenever a node's entities change: this participant's gid and its one
// node with its readers (none) and writers.
void Participant::announce_graph() {
  rmw_dds_common::msg::dds_::NodeEntitiesInfo_ node;
  node.node_namespace("/");
  node.node_name(node_name_);
  for (fdds::DataWriter* w : node_writers_) node.writer_gid_seq().push_back(gid_of(w->guid()));
  rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_ info;
  info.gid(gid_of(participant_->guid()));
  info.node_entities_info_seq().push_back(node);
  if (!graph_writer_->write(&info)) spdlog::warn("ROS 2 bridge: cannot write the node's graph information");
}

}  // namespace railsan::ros2
