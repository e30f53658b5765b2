// The distributed runtime with real railsan-server and railsan-agent processes over real Fast DDS
// (shared memory on this host). Each test uses its own DDS domain, checks /dev/shm afterwards and
// kills whatever it started.
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include <regex>
#include <map>
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>

#include "dds/node.h"
#include "mapio/map_loader.h"
#include "process_support.h"
#include "protocol/codec.h"

namespace railsan::test {
namespace {
namespace fs = std::filesystem;
using namespace std::chrono_literals;

// The Fast DDS profile of every process a test starts: shared memory unless RAILSAN_TEST_PROFILE
// names another file of deploy/fastdds/ (e.g. udp.xml).
std::string profile_path() {
  const char* name = std::getenv("RAILSAN_TEST_PROFILE");
  return std::string(RAILSAN_SOURCE_DATA_DIR) + "/deploy/fastdds/" + (name && *name ? name : "shm.xml");
}
const std::string kProfile = "FASTRTPS_DEFAULT_PROFILES_FILE=" + profile_path();

class DdsRuntime : public ::testing::Test {
 protected:
  void SetUp() override {
    scratch_ = std::make_unique<ScratchDir>("railsan_dds");
    dir_ = scratch_->path();
    setenv("FASTRTPS_DEFAULT_PROFILES_FILE", profile_path().c_str(), 1);
  }
  void TearDown() override { scratch_.reset(); }

  std::unique_ptr<Process> server(int domain, std::vector<std::string> extra) {
    std::vector<std::string> argv{bin("railsan-server"), "--domain", std::to_string(domain), "--map", default_map(),
                                  "--out", (dir_ / "run").string(), "--frame-every", "0", "--progress", "--join-timeout",
                                  join_timeout()};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return std::make_unique<Process>(argv, dir_ / "server.out", dir_ / "server.log", std::vector<std::string>{kProfile});
  }
  std::unique_ptr<Process> agent(int domain, int id, const std::string& policy = "greedy") {
    return std::make_unique<Process>(
        std::vector<std::string>{bin("railsan-agent"), "--id", std::to_string(id), "--domain", std::to_string(domain),
                                 "--policy", policy},
        dir_ / ("agent" + std::to_string(id) + ".out"), dir_ / ("agent" + std::to_string(id) + ".log"),
        std::vector<std::string>{kProfile});
  }
  int last_progress_step() const { return last_progress().second; }
  // (episode, step) of the server's last progress line; (-1, -1) before the first.
  std::pair<int, int> last_progress() const {
    const auto lines = split_lines(read_file(dir_ / "server.out"));
    for (auto it = lines.rbegin(); it != lines.rend(); ++it) {
      std::istringstream in(*it);
      std::string word;
      int e = 0, n = 0, step = 0;
      if (in >> word >> e >> n >> step && word == "progress") return {e, step};
    }
    return {-1, -1};
  }
  nlohmann::json summary() const { return nlohmann::json::parse(read_file(dir_ / "run" / "summary.json")); }
  std::vector<std::vector<std::string>> episodes() const {
    std::vector<std::vector<std::string>> rows;
    const auto lines = split_lines(read_file(dir_ / "run" / "episodes.csv"));
    for (std::size_t i = 1; i < lines.size(); ++i) rows.push_back(split_csv(lines[i]));
    return rows;
  }

  std::unique_ptr<ScratchDir> scratch_;
  fs::path dir_;
};

// No process of this test's domain may survive it.
bool no_process_on_domain(int domain) {
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string cmd = read_file(e.path() / "cmdline");
    std::string flat;
    for (char c : cmd) flat += c == '\0' ? ' ' : c;
    if (flat.find("railsan-") != std::string::npos && flat.find("--domain " + std::to_string(domain) + " ") != std::string::npos) {
      return false;
    }
  }
  return true;
}

TEST_F(DdsRuntime, AFullRunOverDdsEqualsTheInProcessSimulation) {
  ShmGuard shm;
  const int domain = test_domain(1);
  const std::string common = " --robots 3 --episodes 2 --seed 11 --frame-every 0 --no-progress --log-level warn --out ";
  ASSERT_EQ(std::system((bin("railsan") + " run --runtime dds --domain " + std::to_string(domain) + common +
                         (dir_ / "dds").string() + " 2>" + (dir_ / "dds.err").string()).c_str()), 0)
      << read_file(dir_ / "dds.err");
  ASSERT_EQ(std::system((bin("railsan") + " run --runtime in-process" + common + (dir_ / "local").string()).c_str()), 0);
  for (const char* file : {"steps.csv", "episodes.csv", "timeline.csv"}) {
    const std::string dds = read_file(dir_ / "dds" / file), local = read_file(dir_ / "local" / file);
    EXPECT_GT(dds.size(), 100u) << file;
    EXPECT_EQ(dds, local) << file << " differs between the distributed and the in-process run";
  }
  const auto s = nlohmann::json::parse(read_file(dir_ / "dds" / "summary.json"));
  EXPECT_EQ(s["runtime"], "dds");
  EXPECT_EQ(s["agents_lost"], 0);
  EXPECT_EQ(s["steps_with_missing_actions"], 0);
  for (const auto& [kind, count] : s["rejected"].items()) EXPECT_EQ(count, 0) << kind;
  EXPECT_TRUE(fs::exists(dir_ / "dds" / "logs" / "agent-2.log"));
  EXPECT_TRUE(no_process_on_domain(domain));
}

TEST_F(DdsRuntime, LearningAgentsOverDdsEqualTheInProcessRunToo) {
  ShmGuard shm;
  const int domain = test_domain(6);
  const std::string common =
      " --robots 2 --policy dqn --dqn-preset small --episodes 1 --seed 5 --frame-every 0 --no-progress --log-level warn --out ";
  ASSERT_EQ(std::system((bin("railsan") + " run --runtime dds --domain " + std::to_string(domain) + common +
                         (dir_ / "dds").string() + " 2>" + (dir_ / "dds.err").string()).c_str()), 0)
      << read_file(dir_ / "dds.err");
  ASSERT_EQ(std::system((bin("railsan") + " run --runtime in-process" + common + (dir_ / "local").string()).c_str()), 0);
  const std::string dds = read_file(dir_ / "dds" / "steps.csv");
  EXPECT_GT(split_lines(dds).size(), 2u * 100u);  // the learners took over 100 steps each...
  EXPECT_EQ(dds, read_file(dir_ / "local" / "steps.csv"));  // ...the same ones in both runtimes
  EXPECT_EQ(split_csv(split_lines(read_file(dir_ / "dds" / "episodes.csv"))[1])[3], "dqn");
}

TEST_F(DdsRuntime, AnAgentKilledMidEpisodeIsDroppedWithinTwoSecondsAndTheEpisodeFinishes) {
  ShmGuard shm;
  const int domain = test_domain(2);
  // A long episode (6000 steps; a moving crowd keeps re-contaminating, so 100% clean is out of reach)
  // and a long action timeout: only liveliness can unblock the step the dead agent never answers.
  auto s = server(domain, {"--agents", "3", "--episodes", "1", "--action-timeout-ms", "20000", "--set",
                           "episode.max_steps=6000", "--set", "episode.goal_clean_fraction=1", "--set", "crowd.moving=true"});
  auto a0 = agent(domain, 0), a1 = agent(domain, 1), a2 = agent(domain, 2);
  ASSERT_TRUE(eventually([&] { return last_progress_step() >= 200; }, 30s)) << read_file(dir_ / "server.log");
  a1->signal(SIGKILL);
  const auto killed = std::chrono::steady_clock::now();
  ASSERT_TRUE(a1->wait_for(5s));
  ASSERT_TRUE(eventually([&] { return contains(dir_ / "server.log", "agent 1 lost"); }, 10s));
  const auto detected_ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - killed).count();
  std::printf("[ measured ] SIGKILLed agent dropped after %lld ms\n", static_cast<long long>(detected_ms));
  EXPECT_LT(detected_ms, 2000);

  ASSERT_TRUE(s->wait_for(60s));
  EXPECT_EQ(s->status(), 0) << read_file(dir_ / "server.log");
  const auto rows = episodes();
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0][2], "3");     // the robot stays in the episode...
  EXPECT_EQ(rows[0][4], "6000");  // ...which runs to its end
  // ...idle after the kill: agent 1's last step row has acted = 0, the others acted.
  const auto steps = split_lines(read_file(dir_ / "run" / "steps.csv"));
  const auto last = split_csv(steps.back());
  EXPECT_EQ(last[0] + "," + last[1], "1,6000");
  const auto log_tail = [&] {
    const auto lines = split_lines(read_file(dir_ / "server.log"));
    std::string tail;
    for (std::size_t i = lines.size() > 15 ? lines.size() - 15 : 0; i < lines.size(); ++i) tail += lines[i] + "\n";
    return tail;
  };
  for (std::size_t i = steps.size() - 3; i < steps.size(); ++i) {
    const auto f = split_csv(steps[i]);
    EXPECT_EQ(f[11], f[2] == "1" ? "0" : "1") << steps[i] << "\nserver log:\n" << log_tail();
  }
  EXPECT_EQ(summary()["agents_lost"], 1);
  EXPECT_EQ(summary()["steps_with_missing_actions"], 0);  // liveliness, not the timeout, released the step
  ASSERT_TRUE(a0->wait_for(10s));
  ASSERT_TRUE(a2->wait_for(10s));
  EXPECT_EQ(a0->status(), 0);
  // The killed agent could not remove its shared-memory segments: once every process has ended,
  // clean them as `railsan run` does after a kill (the ShmGuard then checks nothing is left).
  shm.remove_leftovers();
}

// Every (episode, step[, agent]) key of a CSV file of the run folder, counted.
std::map<std::string, int> key_counts(const fs::path& file, int key_fields) {
  std::map<std::string, int> counts;
  const auto lines = split_lines(read_file(file));
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const auto f = split_csv(lines[i]);
    std::string key;
    for (int k = 0; k < key_fields; ++k) key += f.at(static_cast<std::size_t>(k)) + ",";
    ++counts[key];
  }
  return counts;
}

TEST_F(DdsRuntime, AKilledServerResumesItsRunFromThePersistedStateWithNothingLostOrDoubled) {
  ShmGuard shm;
  const int domain = test_domain(8);
  const std::vector<std::string> args{"--agents", "2", "--episodes", "3", "--resume", "--persist-every", "7",
                                      "--mode", "realtime", "--tick-ms", "4"};
  auto s = server(domain, args);
  auto a0 = agent(domain, 0), a1 = agent(domain, 1);
  ASSERT_TRUE(eventually([&] { return last_progress() >= std::pair{2, 30}; }, 60s)) << read_file(dir_ / "server.log");
  s->signal(SIGKILL);
  ASSERT_TRUE(s->wait_for(5s));
  const int killed_at = last_progress_step();
  ASSERT_TRUE(fs::exists(dir_ / "run" / "server-state.bin"));

  auto s2 = server(domain, args);
  ASSERT_TRUE(s2->wait_for(90s));
  ASSERT_EQ(s2->status(), 0) << read_file(dir_ / "server.log");
  // It went on with episode 2 from its last save: at most persist-every steps before the kill.
  const std::string log = read_file(dir_ / "server.log");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(log, m, std::regex("episode 2/3 resumes at step (\\d+)"))) << log;
  const int resumed_at = std::stoi(m[1]);
  std::printf("[ measured ] killed at step %d, resumed at step %d\n", killed_at, resumed_at);
  EXPECT_GT(resumed_at, 0);
  EXPECT_LE(resumed_at, killed_at);
  EXPECT_GE(resumed_at, killed_at - 7 - 2);  // the progress line may trail the step by a little

  // Every episode once; every step of every episode once in the timeline, once per robot in steps.csv.
  const auto rows = episodes();
  ASSERT_EQ(rows.size(), 3u);
  const auto timeline = key_counts(dir_ / "run" / "timeline.csv", 2);
  const auto steps = key_counts(dir_ / "run" / "steps.csv", 3);
  for (int e = 1; e <= 3; ++e) {
    EXPECT_EQ(rows[static_cast<std::size_t>(e - 1)][0], std::to_string(e));
    const int n = std::stoi(rows[static_cast<std::size_t>(e - 1)][4]);
    for (int t = 0; t <= n; ++t) {
      EXPECT_EQ(timeline.count(fmt::format("{},{},", e, t)) ? timeline.at(fmt::format("{},{},", e, t)) : 0, 1)
          << "episode " << e << " step " << t;
      for (int a = 0; a < 2 && t > 0; ++a) {
        const std::string key = fmt::format("{},{},{},", e, t, a);
        EXPECT_EQ(steps.count(key) ? steps.at(key) : 0, 1) << key;
      }
    }
  }
  std::size_t timeline_rows = 0, step_rows = 0;
  for (const auto& [k, n] : timeline) timeline_rows += static_cast<std::size_t>(n);
  for (const auto& [k, n] : steps) step_rows += static_cast<std::size_t>(n);
  std::size_t expected_steps = 0;
  for (const auto& r : rows) expected_steps += static_cast<std::size_t>(std::stoi(r[4]));
  EXPECT_EQ(timeline_rows, expected_steps + 3);
  EXPECT_EQ(step_rows, 2 * expected_steps);
  EXPECT_EQ(summary()["resumes"], 1);
  EXPECT_EQ(summary()["episodes_completed"], 3) << summary().dump();  // the summary covers the episodes before the kill

  // A finished run resumed again does nothing and says so.
  auto s3 = server(domain, args);
  ASSERT_TRUE(s3->wait_for(30s));
  EXPECT_EQ(s3->status(), 0);
  EXPECT_TRUE(contains(dir_ / "server.log", "is complete (3 episodes); nothing to resume"));
  EXPECT_EQ(episodes().size(), 3u);
  ASSERT_TRUE(a0->wait_for(10s));
  ASSERT_TRUE(a1->wait_for(10s));
  shm.remove_leftovers();  // the killed server's segments
}

TEST_F(DdsRuntime, AStateOfAnotherRunOrABrokenOneIsRefusedByName) {
  ShmGuard shm;
  const int domain = test_domain(9);
  auto s = server(domain, {"--agents", "0", "--episodes", "1", "--seed", "5", "--set", "episode.max_steps=3"});
  ASSERT_TRUE(s->wait_for(30s));
  ASSERT_EQ(s->status(), 0) << read_file(dir_ / "server.log");
  const fs::path state = dir_ / "run" / "server-state.bin";
  ASSERT_TRUE(fs::exists(state));
  // Another seed: another run.
  auto other = server(domain, {"--agents", "0", "--episodes", "1", "--seed", "6", "--resume", "--set", "episode.max_steps=3"});
  ASSERT_TRUE(other->wait_for(30s));
  EXPECT_EQ(other->status(), 1);
  EXPECT_TRUE(contains(dir_ / "server.log", "the run seed is 5 in the saved state, 6 now")) << read_file(dir_ / "server.log");
  // A flipped byte: the checksum names the file.
  std::string bytes = read_file(state);
  bytes[bytes.size() / 2] = static_cast<char>(bytes[bytes.size() / 2] ^ 0x5a);
  std::ofstream(state, std::ios::binary | std::ios::trunc) << bytes;
  auto broken = server(domain, {"--agents", "0", "--episodes", "1", "--seed", "5", "--resume", "--set", "episode.max_steps=3"});
  ASSERT_TRUE(broken->wait_for(30s));
  EXPECT_EQ(broken->status(), 1);
  EXPECT_TRUE(contains(dir_ / "server.log", state.string())) << read_file(dir_ / "server.log");
  // Nothing of the run was touched by the refusals.
  EXPECT_EQ(episodes().size(), 1u);
}

// A passive observer built as docs/dds.md tells a client (deploy/fastdds/observer.xml: its
// participant and reader profiles) that takes nothing until the run is over, the most an observer
// can lag: its reader of the observer profile (64 samples) still holds all 41 frames of a 40-step
// episode, and a reader with the QoS table's depth (2) beside it only the last two.
class LateObserver {
 public:
  explicit LateObserver(int domain) {
    auto* factory = dds::fdds::DomainParticipantFactory::get_instance();
    const std::string profiles = std::string(RAILSAN_SOURCE_DATA_DIR) + "/deploy/fastdds/observer.xml";
    EXPECT_EQ(factory->load_XML_profiles_file(profiles), eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);
    participant_ = factory->create_participant_with_profile(domain, "railsan_observer");
    EXPECT_NE(participant_, nullptr);
    type_ = dds::fdds::TypeSupport(new msg::HeatmapFramePubSubType());
    type_.register_type(participant_);
    auto* topic = participant_->create_topic(dds::topics::Heatmap::kName, type_.get_type_name(), dds::fdds::TOPIC_QOS_DEFAULT);
    subscriber_ = participant_->create_subscriber(dds::fdds::SUBSCRIBER_QOS_DEFAULT);
    deep_ = subscriber_->create_datareader_with_profile(topic, "railsan_observer_reader");
    shallow_ = subscriber_->create_datareader(topic, dds::reader_qos(dds::topics::Heatmap::kQos));
    EXPECT_NE(deep_, nullptr);
    EXPECT_NE(shallow_, nullptr);
    if (deep_) {
      EXPECT_EQ(deep_->get_qos().history().depth, 64);
    }
  }
  ~LateObserver() {
    participant_->delete_contained_entities();
    dds::fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
  // (episode, step) of every frame a reader holds, taken now.
  static std::vector<std::pair<std::uint32_t, std::uint32_t>> take_all(dds::fdds::DataReader* r) {
    std::vector<std::pair<std::uint32_t, std::uint32_t>> frames;
    msg::HeatmapFrame f;
    dds::fdds::SampleInfo info;
    while (r->take_next_sample(&f, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) frames.emplace_back(f.episode(), f.step());
    }
    return frames;
  }
  dds::fdds::DataReader* deep() { return deep_; }
  dds::fdds::DataReader* shallow() { return shallow_; }
  // Both readers have matched a heatmap writer (the server's).
  bool matched() const {
    for (auto* r : {deep_, shallow_}) {
      dds::fdds::SubscriptionMatchedStatus st;
      if (!r || r->get_subscription_matched_status(st) != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK ||
          st.current_count < 1)
        return false;
    }
    return true;
  }

 private:
  dds::fdds::DomainParticipant* participant_ = nullptr;
  dds::fdds::Subscriber* subscriber_ = nullptr;
  dds::fdds::DataReader* deep_ = nullptr;
  dds::fdds::DataReader* shallow_ = nullptr;
  dds::fdds::TypeSupport type_;
};

TEST_F(DdsRuntime, AnObserverWithTheObserverProfileHoldsEveryFrameUpToItsDepth) {
  ShmGuard shm;
  const int domain = test_domain(12);
  LateObserver observer(domain);  // before the server: it must see the first frame too
  auto s = server(domain, {"--agents", "2", "--episodes", "1", "--set", "episode.max_steps=40", "--set",
                           "episode.goal_clean_fraction=1", "--keep-samples", "64"});
  // The agents start once the observer has matched the server's writer: an episode of 40 greedy
  // steps lasts half a second, shorter than discovery takes on a loaded host (CI saw no frame).
  ASSERT_TRUE(eventually([&] { return observer.matched(); }, 30s)) << read_file(dir_ / "server.log");
  auto a0 = agent(domain, 0), a1 = agent(domain, 1);
  ASSERT_TRUE(s->wait_for(60s));
  EXPECT_EQ(s->status(), 0) << read_file(dir_ / "server.log");
  for (auto* a : {a0.get(), a1.get()}) EXPECT_TRUE(a->wait_for(15s));
  std::vector<std::pair<std::uint32_t, std::uint32_t>> expected;
  for (std::uint32_t step = 0; step <= 40; ++step) expected.emplace_back(1, step);  // step 0 (before any move) to 40
  EXPECT_EQ(LateObserver::take_all(observer.deep()), expected);
  const std::vector<std::pair<std::uint32_t, std::uint32_t>> last_two{{1, 39}, {1, 40}};
  EXPECT_EQ(LateObserver::take_all(observer.shallow()), last_two);
}

TEST_F(DdsRuntime, ALateJoinerReceivesTheMapAndPlaysTheNextEpisode) {
  ShmGuard shm;
  const int domain = test_domain(3);
  auto s = server(domain, {"--agents", "2", "--episodes", "3", "--set", "episode.max_steps=4000", "--set",
                           "episode.goal_clean_fraction=1", "--set", "crowd.moving=true"});
  auto a0 = agent(domain, 0), a1 = agent(domain, 1);
  ASSERT_TRUE(eventually([&] { return contains(dir_ / "server.log", "episode 1/3 starts"); }, 30s));
  auto late = agent(domain, 2, "random");
  ASSERT_TRUE(eventually([&] { return contains(dir_ / "agent2.log", "got station 'termini' (100 x 172)"); }, 20s));
  ASSERT_TRUE(s->wait_for(90s));
  EXPECT_EQ(s->status(), 0) << read_file(dir_ / "server.log");
  const auto rows = episodes();
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0][2], "2");
  EXPECT_EQ(rows[1][2], "3");
  EXPECT_EQ(rows[2][2], "3");
  EXPECT_EQ(rows[1][3], "greedy+random");
  EXPECT_TRUE(contains(dir_ / "server.log", "agent 2 joined (policy random, footprint radius 1, speed 1); it plays from the next episode"));
  for (auto* a : {a0.get(), a1.get(), late.get()}) {
    ASSERT_TRUE(a->wait_for(10s));
    EXPECT_EQ(a->status(), 0);
  }
}

TEST_F(DdsRuntime, RealTimeModeStepsOnAFixedTickWithoutWaiting) {
  ShmGuard shm;
  const int domain = test_domain(5);
  // 150 steps at a 20 ms tick with 2 agents: the tick neither waits for late actions nor runs
  // ahead, so the episode takes about 3 s however fast the agents answer.
  auto s = server(domain, {"--agents", "2", "--episodes", "1", "--mode", "realtime", "--tick-ms", "20", "--set",
                           "episode.max_steps=150", "--set", "episode.goal_clean_fraction=1", "--set", "crowd.moving=true"});
  auto a0 = agent(domain, 0), a1 = agent(domain, 1);
  ASSERT_TRUE(eventually([&] { return contains(dir_ / "server.log", "episode 1/1 starts"); }, 30s));
  const auto started = std::chrono::steady_clock::now();
  ASSERT_TRUE(s->wait_for(30s));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  EXPECT_EQ(s->status(), 0) << read_file(dir_ / "server.log");
  EXPECT_GT(seconds, 150 * 0.020 * 0.9);  // the tick paced the episode...
  const auto rows = episodes();
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0][4], "150");
  EXPECT_EQ(summary()["mode"], "realtime");
  // ...and the robots moved: most steps of the second half had both actions in time (in the first,
  // a loaded host may still be matching the robots' result readers, which the tick does not wait for).
  std::size_t acted = 0, total = 0, late_half = 0;
  const auto steps = split_lines(read_file(dir_ / "run" / "steps.csv"));
  for (std::size_t i = 1; i < steps.size(); ++i, ++total) {
    const auto f = split_csv(steps[i]);
    if (std::stoi(f[1]) <= 75) continue;  // steps count from 1
    ++late_half;
    acted += f[11] == "1";
  }
  EXPECT_EQ(total, 300u);
  EXPECT_EQ(late_half, 150u);
  EXPECT_GT(acted, late_half / 2);
  for (auto* a : {a0.get(), a1.get()}) {
    ASSERT_TRUE(a->wait_for(10s));
    EXPECT_EQ(a->status(), 0);
  }
}

// --max-agents: a second robot that says hello while the one allowed is alive is refused
// (fleet_full) and never plays; it still ends with the run. A limit below --agents is refused.
TEST_F(DdsRuntime, AFullFleetRefusesAnotherRobot) {
  ShmGuard shm;
  const int domain = test_domain(10);
  // One paced episode of 10 s (200 steps of 50 ms): the server is still there when robot 1 comes.
  auto s = server(domain, {"--agents", "1", "--max-agents", "1", "--episodes", "1", "--mode", "realtime", "--tick-ms", "50",
                           "--set", "episode.max_steps=200", "--set", "episode.goal_clean_fraction=1"});
  auto a0 = agent(domain, 0);
  ASSERT_TRUE(eventually([&] { return contains(dir_ / "server.log", "agent 0 joined"); }, 30s)) << read_file(dir_ / "server.log");
  auto a1 = agent(domain, 1);
  EXPECT_TRUE(eventually([&] { return contains(dir_ / "server.log", "(fleet_full; 1 so far)"); }, 10s))
      << read_file(dir_ / "server.log");
  ASSERT_TRUE(s->wait_for(60s));
  EXPECT_EQ(s->status(), 0) << read_file(dir_ / "server.log");
  EXPECT_GE(summary()["rejected"]["fleet_full"], 1);
  EXPECT_FALSE(contains(dir_ / "server.log", "agent 1 joined"));
  const auto rows = episodes();
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0][2], "1");
  for (auto* a : {a0.get(), a1.get()}) {
    ASSERT_TRUE(a->wait_for(10s));
    EXPECT_EQ(a->status(), 0);
  }

  const fs::path out = dir_ / "never";
  Process bad({bin("railsan-server"), "--domain", std::to_string(domain), "--map", default_map(), "--out", out.string(),
               "--agents", "3", "--max-agents", "2"},
              dir_ / "bad.out", dir_ / "bad.log", {kProfile});
  ASSERT_TRUE(bad.wait_for(10s));
  EXPECT_EQ(bad.status(), 1);
  EXPECT_TRUE(contains(dir_ / "bad.log", "--max-agents 2 is below --agents 3")) << read_file(dir_ / "bad.log");
  EXPECT_FALSE(fs::exists(out));
}

// A participant of the test's own plays the intruder on the server's domain. Agents write in their
// own partitions (agent/<id>), so the intruder has writers in the partition of every id it uses.
class Intruder {
 public:
  static constexpr std::uint32_t kIds[] = {0, 50, 51, 52, 53, 54, 55, 60, 77};
  explicit Intruder(int domain)
      : node_(domain, "intruder"),
        frame_(node_),
        control_(node_),
        map_reader_(node_,
                    [this](msg::StationMap&& m, const auto&) {
                      std::lock_guard<std::mutex> lock(mutex_);
                      map_ = m;
                    }),
        control_reader_(node_, [this](msg::EpisodeControl&& c, const auto&) {
          std::lock_guard<std::mutex> lock(mutex_);
          if (c.event() == msg::EPISODE_START) starts_.push_back(c);
        }) {
    for (std::uint32_t id : kIds) {
      const std::string partition = dds::agent_partition(id);
      hello_[id] = std::make_unique<dds::Writer<dds::topics::AgentHello>>(node_, partition);
      action_[id] = std::make_unique<dds::Writer<dds::topics::AgentAction>>(node_, partition);
      telemetry_[id] = std::make_unique<dds::Writer<dds::topics::AgentTelemetry>>(node_, partition);
    }
  }

  // Whether the server has matched every one of the writers it reads (it opens a partition's
  // readers when it discovers a writer there); telemetry is volatile, and a sample written before
  // the match would be lost.
  bool server_matched() const {
    for (std::uint32_t id : kIds) {
      if (hello_.at(id)->matched() == 0 || action_.at(id)->matched() == 0 || telemetry_.at(id)->matched() == 0) return false;
    }
    return true;
  }
  // Whether `agents` agents have matched the forged frames' writer (only agents read heatmaps; the
  // controls' writer is also matched by the intruder's own reader, and keeps its samples for late
  // readers).
  bool agents_matched(std::size_t agents) const { return frame_.matched() >= agents; }
  std::optional<msg::StationMap> map() {
    std::lock_guard<std::mutex> lock(mutex_);
    return map_;
  }
  std::optional<msg::EpisodeControl> start_of(std::uint32_t episode) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& c : starts_)
      if (c.episode() == episode) return c;
    return std::nullopt;
  }
  // Written in the partition of `id`, or of `partition_of` (another agent's).
  void hello(std::uint32_t id, std::uint32_t protocol, std::uint32_t run_id, std::uint64_t hash, int footprint = -1,
             int speed = 1, std::optional<std::uint32_t> partition_of = std::nullopt) {
    const auto m = *map();
    msg::AgentHello h;
    h.agent_id(id);
    h.protocol(protocol);
    h.incarnation(1);
    h.policy("intruder");
    h.run_id(run_id);
    h.map_rows(m.rows());
    h.map_cols(m.cols());
    h.map_hash(hash);
    h.footprint_radius_cells(footprint);
    h.speed_cells(speed);
    hello_.at(partition_of.value_or(id))->write(h);
    std::this_thread::sleep_for(50ms);
  }
  void act(std::uint32_t id, std::uint32_t run_id, std::uint32_t episode, std::uint32_t step, int action) {
    msg::AgentAction a;
    a.agent_id(id);
    a.run_id(run_id);
    a.episode(episode);
    a.step(step);
    a.action(static_cast<std::uint8_t>(action));
    action_.at(id)->write(a);
    std::this_thread::sleep_for(50ms);
  }
  void telemetry(std::uint32_t id, std::uint32_t run_id, std::uint32_t episode) {
    msg::AgentTelemetry t;
    t.agent_id(id);
    t.run_id(run_id);
    t.episode(episode);
    t.episode_return(1e9);
    telemetry_.at(id)->write(t);
    std::this_thread::sleep_for(50ms);
  }
  void bad_frame(std::uint32_t run_id, std::uint32_t episode) {
    msg::HeatmapFrame f;
    f.run_id(run_id);
    f.episode(episode);
    f.step(0);
    f.rows(3);
    f.cols(3);
    f.priority_q(std::vector<std::uint16_t>(9, 65535));
    frame_.write(f);
    std::this_thread::sleep_for(50ms);
  }
  // An episode control whose event is none of the enum's (the wire carries it as a 32-bit number),
  // naming both real agents: not a start.
  void bad_control(std::uint32_t run_id, std::uint32_t episode) {
    msg::EpisodeControl c;
    c.run_id(run_id);
    c.event(static_cast<msg::EpisodeEvent>(7));
    c.episode(episode);
    c.seed(1);
    c.max_steps(10);
    c.footprint_radius_cells(1);
    for (std::uint32_t id : {0u, 1u}) {
      msg::TeamMember m;
      m.agent_id(id);
      m.robot_index(id);
      m.row(1);
      m.col(1);
      m.footprint_radius_cells(1);
      m.speed_cells(1);
      c.team().push_back(m);
    }
    control_.write(c);
    std::this_thread::sleep_for(50ms);
  }
  // The map's size, but the team's cells off the map (and one robot short).
  void frame_with_bad_team(const msg::StationMap& m, std::uint32_t episode) {
    msg::HeatmapFrame f;
    f.run_id(m.run_id());
    f.episode(episode);
    f.step(0);
    f.rows(m.rows());
    f.cols(m.cols());
    f.priority_q(std::vector<std::uint16_t>(static_cast<std::size_t>(m.rows()) * m.cols(), 65535));
    msg::RobotCell c;
    c.row(-5);
    c.col(99999);
    f.robots().push_back(c);
    frame_.write(f);
    std::this_thread::sleep_for(50ms);
  }

 private:
  std::mutex mutex_;
  std::optional<msg::StationMap> map_;
  std::vector<msg::EpisodeControl> starts_;
  dds::Node node_;
  dds::Writer<dds::topics::Heatmap> frame_;
  dds::Writer<dds::topics::EpisodeControl> control_;
  dds::Reader<dds::topics::StationMap> map_reader_;
  dds::Reader<dds::topics::EpisodeControl> control_reader_;
  std::map<std::uint32_t, std::unique_ptr<dds::Writer<dds::topics::AgentHello>>> hello_;
  std::map<std::uint32_t, std::unique_ptr<dds::Writer<dds::topics::AgentAction>>> action_;
  std::map<std::uint32_t, std::unique_ptr<dds::Writer<dds::topics::AgentTelemetry>>> telemetry_;
};

TEST_F(DdsRuntime, HostileMessagesAreRejectedCountedAndTheRunGoesOn) {
  ShmGuard shm;
  const int domain = test_domain(4);
  // Episodes of 4000 steps (long enough for the intruder's first act to happen within episode 1);
  // a step waits at most 100 ms for a silent agent, so the intruder's episode is slow only until it
  // leaves and is dropped.
  auto s = server(domain, {"--agents", "2", "--episodes", "3", "--action-timeout-ms", "100", "--set",
                           "episode.max_steps=4000", "--set", "episode.goal_clean_fraction=1", "--set",
                           "crowd.moving=true"});
  std::unique_ptr<Process> a0, a1;
  {
    // The agents start once the server has matched the intruder's writers (the server waits for
    // them), and the intruder writes once the agents have matched its own: on a loaded host,
    // discovery could otherwise still be going on when the forged samples are written.
    Intruder intruder(domain);
    ASSERT_TRUE(eventually([&] { return intruder.server_matched(); }, 30s)) << read_file(dir_ / "server.log");
    a0 = agent(domain, 0);
    a1 = agent(domain, 1);
    ASSERT_TRUE(eventually([&] {
      return intruder.map().has_value() && intruder.start_of(1).has_value() && intruder.agents_matched(2);
    }, 30s)) << read_file(dir_ / "server.log");
    const auto m = *intruder.map();
    const std::uint32_t run = m.run_id();
    const std::uint64_t hash = m.map_hash();
    intruder.hello(0, protocol::kProtocolVersion, run, hash);       // id held by a live agent: duplicate_agent
    intruder.hello(50, protocol::kProtocolVersion, run, hash ^ 1);  // not the server's map: wrong_map
    intruder.hello(51, 99, run, hash);                              // wrong_protocol
    intruder.hello(52, protocol::kProtocolVersion, run + 1, hash);  // wrong_run
    intruder.hello(53, protocol::kProtocolVersion, run, hash, 1, 0);   // speed 0: bad_body
    intruder.hello(54, protocol::kProtocolVersion, run, hash, 99, 1);  // footprint 99: bad_body
    intruder.hello(55, protocol::kProtocolVersion, run, hash, -1, 1, 0);  // in agent 0's partition: wrong_partition
    intruder.act(77, run, 1, 0, 2);                                 // never said hello: unknown_agent
    intruder.act(0, run, 1, 0, 2);                                  // agent 0's id, not its process: not_owner
    intruder.hello(60, protocol::kProtocolVersion, run, hash);      // a valid newcomer...
    intruder.act(60, run, 1, 0, 2);                                 // ...acting before its episode: not_in_team
    intruder.bad_frame(run, 1);                                     // a 3 x 3 heatmap: the agents drop it
    intruder.frame_with_bad_team(m, 1);                             // robots off the map: dropped too
    intruder.bad_control(run, 9);                                   // event 7: the agents ignore it
    intruder.telemetry(0, run, 1);                                  // telemetry under agent 0's id
    intruder.telemetry(77, run, 1);                                 // from an agent that never said hello
    intruder.telemetry(60, run + 1, 1);                             // of another run
    intruder.telemetry(60, run, 9);                                 // for an episode not played
    ASSERT_TRUE(eventually([&] { return intruder.start_of(2).has_value(); }, 30s));
    bool in_team = false;
    const auto start2 = intruder.start_of(2);  // a copy: ranging over a temporary's team() would dangle
    for (const auto& t : start2->team()) in_team = in_team || t.agent_id() == 60;
    ASSERT_TRUE(in_team);
    intruder.act(60, run, 2, 0, 9);     // bad_action
    intruder.act(60, run, 7, 0, 1);     // wrong_episode
    intruder.act(60, run, 2, 5000, 1);  // wrong_step
  }  // the intruder leaves: the server drops agent 60 and the run goes on
  ASSERT_TRUE(s->wait_for(90s));
  EXPECT_EQ(s->status(), 0) << read_file(dir_ / "server.log");
  const auto r = summary()["rejected"];
  for (const char* kind : {"duplicate_agent", "wrong_map", "wrong_protocol", "unknown_agent", "not_owner", "bad_action",
                           "wrong_episode"}) {
    EXPECT_EQ(r[kind], 1) << kind;
  }
  EXPECT_EQ(r["bad_body"], 2);
  EXPECT_EQ(r["wrong_partition"], 1);
  EXPECT_GE(r["wrong_run"], 1);
  EXPECT_GE(r["not_in_team"], 1);
  EXPECT_GE(r["wrong_step"], 1);
  EXPECT_EQ(r["duplicate_action"], 0);
  const auto rows = episodes();
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[1][2], "3");  // 0, 1 and the intruder's 60
  EXPECT_EQ(rows[2][2], "2");  // 60 dropped when it left
  EXPECT_EQ(summary()["agents_lost"], 1);
  EXPECT_TRUE(contains(dir_ / "agent0.log", "ignored a heatmap of 3 x 3"));
  EXPECT_TRUE(contains(dir_ / "agent1.log", "ignored a heatmap whose 1 robot cells do not match the team of 2"));
  for (const char* log : {"agent0.log", "agent1.log"}) {
    EXPECT_TRUE(contains(dir_ / log, "ignored an episode control of unknown event 7")) << log;
  }
  // Telemetry: the four forged rows rejected; the real agents' rows, one per agent and episode.
  EXPECT_EQ(summary()["telemetry_rejected"], 4);
  EXPECT_EQ(summary()["telemetry_rows"], 6);
  const std::string telemetry = read_file(dir_ / "run" / "telemetry.csv");
  EXPECT_EQ(split_lines(telemetry).size(), 7u);
  EXPECT_EQ(telemetry.find("1000000000"), std::string::npos);
  for (auto* a : {a0.get(), a1.get()}) {
    ASSERT_TRUE(a->wait_for(10s));
    EXPECT_EQ(a->status(), 0);
  }
}

}  // namespace
}  // namespace railsan::test
