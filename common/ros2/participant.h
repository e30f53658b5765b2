#pragma once
// A ROS 2-compatible DDS participant (docs/ros2.md): one ROS node, `railsan` in namespace `/`, on a
// ROS domain, with the transports ROS 2 uses by default (UDPv4 and shared memory: Fast DDS's
// built-in ones, whatever profile railsan's own participant loaded) and the conventions of ROS 2
// Humble's rmw_fastrtps: user data "enclave=/;", and the node's writers announced on
// ros_discovery_info. It only publishes.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "ros2/topics.h"

namespace railsan::ros2 {

namespace fdds = eprosima::fastdds::dds;

// ROS_DOMAIN_ID when it is set to a domain id, else 0 (what a ROS 2 node does).
int ros_domain_from_environment();

// rmw_dds_common's Gid of a DDS entity as rmw_fastrtps makes it: the 16 bytes of its GUID (prefix,
// then entity id), zero-padded to 24.
rmw_dds_common::msg::dds_::Gid_ gid_of(const eprosima::fastrtps::rtps::GUID_t& guid);

class Participant;

// A writer of ROS topic T (a ros2::topics trait).
template <class T>
class Writer {
 public:
  Writer(Participant& participant, const std::string& ros_name);
  bool write(typename T::Type& sample) { return writer_->write(&sample); }
  // Waits (at most `timeout_ms`) until every matched reader acknowledged what was written.
  void flush(int timeout_ms) {
    writer_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(timeout_ms / 1000,
                                                                     static_cast<std::uint32_t>(timeout_ms % 1000) * 1'000'000u));
  }

 private:
  fdds::DataWriter* writer_ = nullptr;
};

class Participant {
 public:
  explicit Participant(int ros_domain, std::string node_name = "railsan");
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  // A writer on the DDS topic of `ros_name` (rt + name); the node's writers are announced again.
  fdds::DataWriter* make_writer(const std::string& ros_name, const std::function<fdds::TypeSupport()>& make_type,
                                RosQos qos);
  int domain() const { return domain_; }

 private:
  fdds::Topic* topic(const std::string& dds_name, const std::function<fdds::TypeSupport()>& make_type);
  void announce_graph();
  int domain_;
  std::string node_name_;
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::DataWriter* graph_writer_ = nullptr;
  std::vector<fdds::DataWriter*> node_writers_;
  std::vector<std::pair<std::string, fdds::Topic*>> topics_;
};

template <class T>
Writer<T>::Writer(Participant& participant, const std::string& ros_name)
    : writer_(participant.make_writer(ros_name, [] { return fdds::TypeSupport(new typename T::PubSubType()); },
                                      T::kQos)) {}

}  // namespace railsan::ros2
