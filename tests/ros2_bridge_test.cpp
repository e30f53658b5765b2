// railsan --ros2 seen from ROS 2's side (docs/ros2.md): an independent subscriber, as a ROS 2 node
// would be (its own participant, ROS 2's default QoS, the ROS types of idl/ros2 and the wire names
// as literal strings; none of the bridge's code), follows a run of real railsan-server and
// railsan-agent processes with --ros2, and what it receives agrees with the run folder. It talks
// UDPv4 only, while railsan's own processes talk over shared memory: the bridge must be on ROS 2's
// default transports. And a `railsan run --ros2` writes what the same run without it writes.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <gtest/gtest.h>
#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "geometry_msgsPubSubTypes.h"
#include "nav_msgsPubSubTypes.h"
#include "process_support.h"
#include "rmw_dds_commonPubSubTypes.h"
#include "runlog/rows.h"

namespace railsan::test {
namespace {
namespace fs = std::filesystem;
namespace fdds = eprosima::fastdds::dds;
using namespace std::chrono_literals;
using OccupancyGrid = nav_msgs::msg::dds_::OccupancyGrid_;
using PoseArray = geometry_msgs::msg::dds_::PoseArray_;
using PoseStamped = geometry_msgs::msg::dds_::PoseStamped_;
using EntitiesInfo = rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_;

// Every sample of one topic, in arrival order.
template <class Message>
class Collector : public fdds::DataReaderListener {
 public:
  void on_data_available(fdds::DataReader* reader) override {
    Message m;
    fdds::SampleInfo info;
    while (reader->take_next_sample(&m, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      std::lock_guard<std::mutex> lock(mutex_);
      samples_.push_back(m);
    }
  }
  void on_subscription_matched(fdds::DataReader*, const fdds::SubscriptionMatchedStatus& s) override {
    matched_ = s.total_count;
  }
  void on_requested_incompatible_qos(fdds::DataReader*, const fdds::RequestedIncompatibleQosStatus& s) override {
    incompatible_ = s.total_count;
  }
  std::atomic<int> matched_{0}, incompatible_{0};
  std::vector<Message> samples() {
    std::lock_guard<std::mutex> lock(mutex_);
    return samples_;
  }

 private:
  std::mutex mutex_;
  std::vector<Message> samples_;
};

// The user data of every participant discovered (once each). Its status mask is none: a
// participant listener that takes DATA_ON_READERS would keep the readers' on_data_available from
// being called. Discovery is reported whatever the mask.
class UserData : public fdds::DomainParticipantListener {
 public:
  void on_participant_discovery(fdds::DomainParticipant*, eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    if (info.status != eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT) return;
    std::lock_guard<std::mutex> lock(mutex_);
    const auto& bytes = info.info.m_userData.data_vec();
    seen_.emplace_back(bytes.begin(), bytes.end());
  }
  std::vector<std::string> seen() {
    std::lock_guard<std::mutex> lock(mutex_);
    return seen_;
  }

 private:
  std::mutex mutex_;
  std::vector<std::string> seen_;
};

// A ROS 2-style node: rmw_qos_profile_default readers (reliable, volatile, keep last 10) on
// /railsan/heatmap, /railsan/robots and the goals; the map as Nav2's map subscribers and RViz read it
// (transient local, keep last 1); ros_discovery_info as rmw_fastrtps reads it.
class RosSubscriber {
 public:
  explicit RosSubscriber(int ros_domain) {
    fdds::DomainParticipantQos qos;
    qos.transport().use_builtin_transports = false;
    qos.transport().user_transports.push_back(std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>());
    participant_ = fdds::DomainParticipantFactory::get_instance()->create_participant(ros_domain, qos, &user_data_,
                                                                                 fdds::StatusMask::none());
    subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    read<nav_msgs::msg::dds_::OccupancyGrid_PubSubType>("rt/railsan/map", true, 1, &map_);
    read<nav_msgs::msg::dds_::OccupancyGrid_PubSubType>("rt/railsan/heatmap", false, 10, &heatmap_);
    read<geometry_msgs::msg::dds_::PoseArray_PubSubType>("rt/railsan/robots", false, 10, &robots_);
    read<geometry_msgs::msg::dds_::PoseStamped_PubSubType>("rt/railsan/robot_0/goal", false, 10, &goals_[0]);
    read<geometry_msgs::msg::dds_::PoseStamped_PubSubType>("rt/railsan/robot_1/goal", false, 10, &goals_[1]);
    read<rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_PubSubType>("ros_discovery_info", true, 1, &graph_);
  }
  ~RosSubscriber() {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
  Collector<OccupancyGrid> map_, heatmap_;
  Collector<PoseArray> robots_;
  Collector<PoseStamped> goals_[2];
  Collector<EntitiesInfo> graph_;
  UserData user_data_;

 private:
  template <class PubSub, class Listener>
  void read(const std::string& topic_name, bool transient_local, int depth, Listener* listener) {
    fdds::TypeSupport type(new PubSub());
    type.register_type(participant_);
    fdds::Topic* topic = participant_->create_topic(topic_name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    fdds::DataReaderQos qos;
    qos.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    qos.durability().kind = transient_local ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
    qos.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    qos.history().depth = depth;
    ASSERT_NE(subscriber_->create_datareader(topic, qos, listener), nullptr) << topic_name;
  }
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
};

// Termini as map_server loads it (termini.yaml: trinary, negate 0, occupied_thresh 0.65,
// free_thresh 0.196), in OccupancyGrid order: the PGM's bottom row first.
std::vector<std::int8_t> termini_as_map_server_loads_it(int& width, int& height) {
  const cv::Mat1b pgm = cv::imread(std::string(RAILSAN_SOURCE_DATA_DIR) + "/maps/termini/termini.pgm", cv::IMREAD_GRAYSCALE);
  width = pgm.cols;
  height = pgm.rows;
  std::vector<std::int8_t> data;
  for (int y = pgm.rows - 1; y >= 0; --y) {
    for (int x = 0; x < pgm.cols; ++x) {
      const double occ = (255.0 - pgm(y, x)) / 255.0;
      data.push_back(occ > 0.65 ? 100 : occ < 0.196 ? 0 : -1);
    }
  }
  return data;
}

struct StepState {  // one row of timeline.csv and the robots after it (steps.csv; none at step 0)
  int episode = 0, step = 0;
  double clean_fraction = 0.0;
  std::vector<std::pair<int, int>> robots;  // (row, col) by agent
};

std::vector<StepState> run_states(const fs::path& run) {
  std::vector<StepState> states;
  std::map<std::pair<int, int>, std::size_t> at;
  for (const auto& t : runlog::read_timeline(run / "timeline.csv").rows) {
    at[{t.episode, t.step}] = states.size();
    states.push_back({t.episode, t.step, t.clean_fraction, {}});
  }
  const auto lines = split_lines(read_file(run / "steps.csv"));
  for (std::size_t i = 1; i < lines.size(); ++i) {  // episode,step,agent,action,row,col,...
    const auto f = split_csv(lines[i]);
    auto& s = states.at(at.at({std::stoi(f[0]), std::stoi(f[1])}));
    EXPECT_EQ(s.robots.size(), static_cast<std::size_t>(std::stoi(f[2]))) << "steps.csv is in agent order";
    s.robots.emplace_back(std::stoi(f[4]), std::stoi(f[5]));
  }
  return states;
}

// The cells of a PoseArray on Termini (1 m cells, origin 0, 100 rows), each pose exactly at a
// cell centre.
std::pair<int, int> cell_of(const geometry_msgs::msg::dds_::Pose_& p) {
  const double x = p.position().x(), y = p.position().y();
  const int col = static_cast<int>(std::floor(x)), row = 100 - 1 - static_cast<int>(std::floor(y));
  EXPECT_DOUBLE_EQ(x, col + 0.5);
  EXPECT_DOUBLE_EQ(y, 100 - 1 - row + 0.5);
  EXPECT_DOUBLE_EQ(p.orientation().w(), 1.0);
  return {row, col};
}

std::vector<std::pair<int, int>> cells_of(const PoseArray& poses) {
  std::vector<std::pair<int, int>> cells;
  for (const auto& p : poses.poses()) {
    cells.push_back(cell_of(p));
  }
  return cells;
}

// Whether a heatmap can be the state of `s`: obstacles 100, and among the free cells those at most
// 4 (priority < 0.045) surely clean, those at most 5 (priority <= 0.055) possibly clean.
bool heatmap_agrees(const OccupancyGrid& heatmap, const std::vector<std::int8_t>& map, const StepState& s) {
  std::size_t free = 0, surely = 0, possibly = 0;
  for (std::size_t i = 0; i < map.size(); ++i) {
    if (map[i] != 0) {
      if (heatmap.data()[i] != 100) return false;
      continue;
    }
    ++free;
    surely += heatmap.data()[i] <= 4;
    possibly += heatmap.data()[i] <= 5;
  }
  const double lo = static_cast<double>(surely) / static_cast<double>(free);
  const double hi = static_cast<double>(possibly) / static_cast<double>(free);
  constexpr double kCsvPrecision = 5e-7;  // timeline.csv writes 6 decimals
  return lo <= s.clean_fraction + kCsvPrecision && s.clean_fraction <= hi + kCsvPrecision;
}

void check_map(const OccupancyGrid& m, const std::vector<std::int8_t>& map, int width, int height) {
  EXPECT_EQ(m.header().frame_id(), "map");
  EXPECT_EQ(m.info().width(), static_cast<std::uint32_t>(width));
  EXPECT_EQ(m.info().height(), static_cast<std::uint32_t>(height));
  EXPECT_FLOAT_EQ(m.info().resolution(), 1.0f);
  EXPECT_DOUBLE_EQ(m.info().origin().position().x(), 0.0);
  EXPECT_DOUBLE_EQ(m.info().origin().position().y(), 0.0);
  EXPECT_DOUBLE_EQ(m.info().origin().orientation().w(), 1.0);
  EXPECT_EQ(m.data(), map) << "/railsan/map is not termini.pgm as map_server loads it";
  EXPECT_GT(m.header().stamp().sec(), 1'700'000'000) << "stamps are wall-clock time";
}

// In order, each heatmap (with the robots of the same stamp, where that sample came too) must be a
// state of the run at or after the previous one's: a reader may miss samples, never reorder them.
// The last one is the run's last state: the bridge waits for it to be acknowledged before it leaves.
void check_steps(const std::vector<OccupancyGrid>& heatmaps, const std::vector<PoseArray>& robots,
                 const std::vector<std::int8_t>& map, const std::vector<StepState>& states) {
  std::map<std::pair<std::int32_t, std::uint32_t>, std::vector<std::pair<int, int>>> robots_at;
  for (const PoseArray& r : robots) {
    ASSERT_EQ(r.poses().size(), 3u);
    robots_at[{r.header().stamp().sec(), r.header().stamp().nanosec()}] = cells_of(r);
  }
  std::size_t j = 0, paired = 0;
  for (std::size_t i = 0; i < heatmaps.size(); ++i) {
    ASSERT_EQ(heatmaps[i].data().size(), map.size());
    const auto it = robots_at.find({heatmaps[i].header().stamp().sec(), heatmaps[i].header().stamp().nanosec()});
    paired += it != robots_at.end();
    auto fits = [&](const StepState& s) {
      const bool robots_fit = s.robots.empty() || it == robots_at.end() || s.robots == it->second;
      return robots_fit && heatmap_agrees(heatmaps[i], map, s);
    };
    while (j < states.size() && !fits(states[j])) ++j;
    ASSERT_LT(j, states.size()) << "heatmap " << i << " of " << heatmaps.size() << " is no state of the run";
  }
  EXPECT_EQ(j, states.size() - 1) << "the last heatmap is not the run's last state";
  EXPECT_GE(paired, robots.size() / 2) << "heatmaps and robots of one step carry one stamp";
}

// Each robot's goals, in order: each is where that robot stood after one of its steps (the cell its
// action led to), later than the previous goal's.
void check_goals(const std::vector<PoseStamped>& goals, std::size_t k, const std::vector<StepState>& states) {
  std::size_t at = 0;
  for (std::size_t i = 0; i < goals.size(); ++i) {
    EXPECT_EQ(goals[i].header().frame_id(), "map");
    const auto cell = cell_of(goals[i].pose());
    while (at < states.size() && (states[at].robots.empty() || states[at].robots[k] != cell)) ++at;
    ASSERT_LT(at, states.size()) << "robot " << k << ": goal " << i << " is no cell it reached";
    ++at;
  }
}

// The ROS 2 graph: the node /railsan with its three writers, a node per robot with one each, and
// Humble's user data on every participant of the bridge.
void check_graph(RosSubscriber& ros) {
  std::map<std::string, std::size_t> writers_of;
  for (const auto& info : ros.graph_.samples()) {
    ASSERT_EQ(info.node_entities_info_seq().size(), 1u);
    const auto& node = info.node_entities_info_seq()[0];
    EXPECT_EQ(node.node_namespace().to_string(), "/");
    EXPECT_TRUE(node.reader_gid_seq().empty());
    writers_of[node.node_name().to_string()] = node.writer_gid_seq().size();
  }
  EXPECT_EQ(writers_of, (std::map<std::string, std::size_t>{{"railsan", 3}, {"railsan_robot_0", 1}, {"railsan_robot_1", 1}}));
  const auto users = ros.user_data_.seen();
  EXPECT_EQ(std::count(users.begin(), users.end(), "enclave=/;"), 3);
}

// The run of both tests: greedy robots, 2 episodes of 60 steps.
const std::vector<std::string> kRun{"--episodes", "2", "--seed", "11", "--set", "episode.max_steps=60", "--frame-every", "0"};
const std::string kProfile = "FASTRTPS_DEFAULT_PROFILES_FILE=" + std::string(RAILSAN_SOURCE_DATA_DIR) + "/deploy/fastdds/shm.xml";

class Ros2Bridge : public ::testing::Test {
 protected:
  ShmGuard shm_;
  ScratchDir scratch_{"railsan_ros2"};
  fs::path dir_ = scratch_.path();
  int domain_ = test_domain(62), ros_domain_ = test_domain(63);
};

// The processes by hand, as on a fleet: the server first, and the robots once the subscriber has
// matched the server's writers (so that it follows the run from its first step). The run waits for
// three robots: the two with --ros2, and once the subscriber has matched both of their goal writers,
// a third without (on a loaded host, discovery over UDP multicast can take longer than a whole
// greedy run, and a robot started last would otherwise race its own discovery). The third one has
// no ROS 2 node: the graph must not show it.
TEST_F(Ros2Bridge, ARosSubscriberGetsTheMapHeatmapRobotsAndGoalsOfARunAsTheRunFolderHasThem) {
  ASSERT_NE(domain_, ros_domain_);
  auto ros = std::make_unique<RosSubscriber>(ros_domain_);
  const std::string rd = std::to_string(ros_domain_);
  std::vector<std::string> server_argv{bin("railsan-server"), "--domain", std::to_string(domain_), "--map", default_map(),
                                       "--out", (dir_ / "run").string(), "--agents", "3", "--join-timeout", "60",
                                       "--ros2", "--ros-domain", rd};
  server_argv.insert(server_argv.end(), kRun.begin(), kRun.end());
  Process server(server_argv, dir_ / "server.out", dir_ / "server.log", {kProfile});
  ASSERT_TRUE(eventually([&] { return ros->heatmap_.matched_ > 0 && ros->robots_.matched_ > 0 && ros->map_.matched_ > 0; }, 20s))
      << "the subscriber never matched the bridge's writers on ROS domain " << ros_domain_ << "; participants seen: "
      << ros->user_data_.seen().size() << "; map writers incompatible: " << ros->map_.incompatible_;
  std::vector<std::unique_ptr<Process>> agents;
  auto start_agent = [&](int k, bool ros2) {
    std::vector<std::string> argv{bin("railsan-agent"), "--id", std::to_string(k), "--domain", std::to_string(domain_),
                                  "--policy", "greedy"};
    if (ros2) argv.insert(argv.end(), {"--ros2", "--ros-domain", rd});
    agents.push_back(std::make_unique<Process>(argv, dir_ / fmt::format("agent{}.out", k), dir_ / fmt::format("agent{}.log", k),
                                               std::vector<std::string>{kProfile}));
  };
  start_agent(0, true);
  start_agent(1, true);
  ASSERT_TRUE(eventually([&] { return ros->goals_[0].matched_ > 0 && ros->goals_[1].matched_ > 0; }, 30s))
      << "the subscriber never matched both robots' goal writers (robot 0: " << ros->goals_[0].matched_
      << ", robot 1: " << ros->goals_[1].matched_ << "); participants seen: " << ros->user_data_.seen().size();
  start_agent(2, false);
  ASSERT_TRUE(server.wait_for(120s)) << read_file(dir_ / "server.log");
  ASSERT_EQ(server.status(), 0) << read_file(dir_ / "server.log");
  for (auto& a : agents) ASSERT_TRUE(a->wait_for(30s));

  int width = 0, height = 0;
  const std::vector<std::int8_t> map = termini_as_map_server_loads_it(width, height);
  ASSERT_TRUE(eventually([&] { return !ros->map_.samples().empty(); }, 5s)) << "no /railsan/map";
  EXPECT_EQ(ros->map_.samples().size(), 1u);
  check_map(ros->map_.samples()[0], map, width, height);
  const std::vector<StepState> states = run_states(dir_ / "run");
  const auto heatmaps = ros->heatmap_.samples();
  const auto robots = ros->robots_.samples();
  std::printf("of %zu states: %zu heatmaps, %zu robot poses, %zu and %zu goals\n", states.size(), heatmaps.size(),
              robots.size(), ros->goals_[0].samples().size(), ros->goals_[1].samples().size());
  // ROS 2's default QoS keeps the last 10: a reader that falls behind a fast run misses steps.
  EXPECT_GE(heatmaps.size(), 10u);
  EXPECT_GE(robots.size(), 10u);
  check_steps(heatmaps, robots, map, states);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_GE(ros->goals_[k].samples().size(), 10u) << "robot " << k;
    check_goals(ros->goals_[k].samples(), k, states);
  }
  check_graph(*ros);
}

// railsan run --ros2 hands --ros2 to the server and the robots, and the bridge only observes: the
// same run without it writes the same files.
TEST_F(Ros2Bridge, ARunWithTheBridgeWritesWhatTheSameRunWithoutItWrites) {
  auto run = [&](const std::string& name, const std::string& extra) {
    std::string command = bin("railsan") + " run --robots 2 --policy greedy --no-progress --log-level warn --domain " +
                          std::to_string(domain_) + extra + " --out " + (dir_ / name).string();
    for (const auto& a : kRun) command += " " + a;
    return std::system((command + " 2>" + (dir_ / (name + ".err")).string()).c_str());
  };
  ASSERT_EQ(run("ros2", " --ros2 --ros-domain " + std::to_string(ros_domain_)), 0) << read_file(dir_ / "ros2.err");
  ASSERT_EQ(run("plain", ""), 0) << read_file(dir_ / "plain.err");
  const auto commands = split_lines(read_file(dir_ / "ros2" / "logs" / "commands.txt"));
  ASSERT_EQ(commands.size(), 3u);
  for (const auto& c : commands) EXPECT_NE(c.find(" --ros2 --ros-domain " + std::to_string(ros_domain_)), std::string::npos) << c;
  for (const char* file : {"episodes.csv", "steps.csv", "timeline.csv"}) {
    const std::string with = read_file(dir_ / "ros2" / file);
    EXPECT_GT(with.size(), 100u) << file;
    EXPECT_EQ(with, read_file(dir_ / "plain" / file)) << file;
  }
}

}  // namespace
}  // namespace railsan::test
