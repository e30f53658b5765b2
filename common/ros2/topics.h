#pragma once
// The ROS 2 topics railsan publishes (docs/ros2.md), each declared once: its ROS name, its type
// and its QoS. On the wire a ROS topic /a/b is the DDS topic rt/a/b (rmw_fastrtps's prefix for
// topics), and a type pkg/msg/T is the DDS type pkg::msg::dds_::T_ (fastddsgen names it so from
// idl/ros2/).
#include <string>
#include <string_view>

#include "geometry_msgsPubSubTypes.h"
#include "nav_msgsPubSubTypes.h"
#include "rmw_dds_commonPubSubTypes.h"

namespace railsan::ros2 {

// Every topic here is RELIABLE and KEEP_LAST (ROS 2's history kind); what differs is durability
// and depth.
struct RosQos {
  bool transient_local = false;
  int depth = 10;
};
// rmw_qos_profile_default: reliable, volatile, keep last 10.
inline constexpr RosQos kRosDefaultQos{false, 10};
// Nav2's map_server publishes /map reliable, transient local, keep last 1: a late viewer gets it.
inline constexpr RosQos kMapServerQos{true, 1};

// The DDS topic of a ROS topic name (absolute, e.g. "/railsan/map").
inline std::string dds_topic(std::string_view ros_name) { return "rt" + std::string(ros_name); }

namespace topics {

template <class Message, class PubSub, RosQos Qos>
struct Topic {
  using Type = Message;
  using PubSubType = PubSub;
  static constexpr RosQos kQos = Qos;
};

struct Map : Topic<nav_msgs::msg::dds_::OccupancyGrid_, nav_msgs::msg::dds_::OccupancyGrid_PubSubType, kMapServerQos> {
  static constexpr const char* kRosName = "/railsan/map";
};
struct Heatmap
    : Topic<nav_msgs::msg::dds_::OccupancyGrid_, nav_msgs::msg::dds_::OccupancyGrid_PubSubType, kRosDefaultQos> {
  static constexpr const char* kRosName = "/railsan/heatmap";
};
struct Robots : Topic<geometry_msgs::msg::dds_::PoseArray_, geometry_msgs::msg::dds_::PoseArray_PubSubType, kRosDefaultQos> {
  static constexpr const char* kRosName = "/railsan/robots";
};
// /railsan/robot_<k>/goal: one per agent, so its name is made at run time (goal_topic).
struct Goal
    : Topic<geometry_msgs::msg::dds_::PoseStamped_, geometry_msgs::msg::dds_::PoseStamped_PubSubType, kRosDefaultQos> {};
inline std::string goal_topic(unsigned agent_id) { return "/railsan/robot_" + std::to_string(agent_id) + "/goal"; }

// The ROS 2 graph (rmw_dds_common): every rmw_fastrtps participant says on this topic which nodes
// it holds and their readers and writers; `ros2 node list` and `ros2 topic info` read it. Not a
// ROS topic: no rt prefix.
inline constexpr const char* kDiscoveryInfoTopic = "ros_discovery_info";
inline constexpr RosQos kDiscoveryInfoQos{true, 1};

}  // namespace topics

}  // namespace railsan::ros2
