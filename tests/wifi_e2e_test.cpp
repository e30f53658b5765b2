// railsan-wifi over real processes: a generated recording replayed into a real railsan-server
// (--crowd wifi) with a real agent. The replay accounts for every record, the server folds the
// observed clusters in at step 0 and every update period, no raw device id reaches the wire, the
// logs or the run folder, and hostile cluster samples are dropped and counted.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <optional>
#include <regex>
#include <set>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "dds/node.h"
#include "mapio/map_loader.h"
#include "process_support.h"
#include "wifi/wifi.h"

namespace railsan::test {
namespace {
namespace fs = std::filesystem;
using namespace std::chrono_literals;

// What a bystander on the DDS domain sees of railsan-wifi's updates.
class Listener {
 public:
  explicit Listener(int domain)
      : node_(domain, "wifi-test-listener", [](const std::string&) {}),
        clusters_(node_,
                  [this](msg::ClusterObservation&& o, const auto&) {
                    std::lock_guard<std::mutex> lock(mutex_);
                    if (!last_ || o.seq() > last_->seq()) last_ = std::move(o);
                  }),
        people_(node_, [this](msg::PeopleObservation&& o, const auto&) {
          std::lock_guard<std::mutex> lock(mutex_);
          for (const auto& p : o.people()) ids_.insert(p.anon_id());
        }) {}
  std::optional<msg::ClusterObservation> last() {
    std::lock_guard<std::mutex> lock(mutex_);
    return last_;
  }
  std::set<std::string> ids() {
    std::lock_guard<std::mutex> lock(mutex_);
    return ids_;
  }

 private:
  std::mutex mutex_;
  std::optional<msg::ClusterObservation> last_;
  std::set<std::string> ids_;
  dds::Node node_;
  dds::Reader<dds::topics::Clusters> clusters_;
  dds::Reader<dds::topics::People> people_;
};

class WifiE2e : public ::testing::Test {
 protected:
  void SetUp() override {
    scratch_ = std::make_unique<ScratchDir>("railsan_wifi_e2e");
    dir_ = scratch_->path();
  }
  std::unique_ptr<Process> start(const std::string& name, std::vector<std::string> argv) {
    return std::make_unique<Process>(std::move(argv), dir_ / (name + ".out"), dir_ / (name + ".log"));
  }
  std::unique_ptr<ScratchDir> scratch_;
  fs::path dir_;
  int domain_ = test_domain(90);
};

TEST_F(WifiE2e, AReplayIsAccountedForFoldedAtItsPeriodAndNeverShowsARawId) {
  ShmGuard shm;
  const std::string d = std::to_string(domain_);
  const fs::path recording = dir_ / "morning.csv";
  auto gen = start("generate", {bin("railsan-wifi"), "generate", "--out", recording.string(), "--from-h", "8", "--to-h",
                                "8.1", "--scale", "0.2", "--seed", "4"});
  ASSERT_TRUE(gen->wait_for(60s));
  ASSERT_EQ(gen->status(), 0) << read_file(dir_ / "generate.log");
  const auto lines = split_lines(read_file(recording));
  ASSERT_GT(lines.size(), 100u);
  std::set<std::string> macs;  // the raw device ids, as the recording holds them
  for (std::size_t i = 1; i < lines.size(); ++i) macs.insert(split_csv(lines[i]).at(1));
  ASSERT_GT(macs.size(), 10u);
  ASSERT_TRUE(std::regex_match(*macs.begin(), std::regex("02(:[0-9a-f]{2}){5}")));

  // The replay runs first, 40x faster than the recording (people updates are VOLATILE: the listener
  // must have matched before they go out), and stays on the domain a while: the server, started
  // after it, gets its last cluster update (TRANSIENT_LOCAL), so every fold uses that one.
  Listener listener(domain_);
  auto wifi = start("wifi", {bin("railsan-wifi"), "replay", recording.string(), "--speed", "40", "--linger-s", "20",
                             "--domain", d, "--report", (dir_ / "report.json").string()});
  ASSERT_TRUE(eventually([&] { return fs::exists(dir_ / "report.json"); }, 30s)) << read_file(dir_ / "wifi.log");
  const auto report = nlohmann::json::parse(read_file(dir_ / "report.json"));
  EXPECT_EQ(report["read"], lines.size() - 1);  // every data line of the file
  EXPECT_EQ(report["read"].get<std::uint64_t>(),
            report["used"].get<std::uint64_t>() + report["rejected_total"].get<std::uint64_t>());
  std::uint64_t by_reason = 0;
  for (const auto& [why, n] : report["rejected"].items()) by_reason += n.get<std::uint64_t>();
  EXPECT_EQ(by_reason, report["rejected_total"].get<std::uint64_t>());
  ASSERT_TRUE(eventually([&] { return listener.last() && listener.last()->seq() == report["updates"]; }, 10s));

  auto server = start("server", {bin("railsan-server"), "--domain", d, "--map", default_map(), "--out",
                                 (dir_ / "run").string(), "--agents", "1", "--episodes", "1", "--crowd", "wifi",
                                 "--frame-every", "0", "--set", "episode.max_steps=45", "--join-timeout", join_timeout()});
  auto agent = start("agent", {bin("railsan-agent"), "--id", "0", "--domain", d, "--policy", "greedy"});
  ASSERT_TRUE(server->wait_for(60s));
  EXPECT_EQ(server->status(), 0) << read_file(dir_ / "server.log");
  ASSERT_TRUE(agent->wait_for(10s));
  wifi->signal(SIGINT);
  ASSERT_TRUE(wifi->wait_for(10s));

  // The last update's clusters that fall on the floor, folded at steps 0, 15, 30 and 45.
  const sim::StationMap map = mapio::load_station_map(default_map());
  std::uint64_t on_floor = 0;
  const auto last = listener.last();  // a copy: ranging over a temporary's clusters() would dangle
  for (const auto& c : last->clusters()) {
    const auto cell = wifi::map_point_to_cell(map, {c.x_m(), c.y_m()});
    on_floor += cell && map.is_free(*cell);
  }
  ASSERT_GT(on_floor, 0u);
  const auto summary = nlohmann::json::parse(read_file(dir_ / "run" / "summary.json"));
  EXPECT_EQ(summary["crowd"], "wifi");
  EXPECT_EQ(summary["wifi"]["last_seq"], report["updates"]);
  EXPECT_EQ(summary["wifi"]["updates_folded"], 4);
  EXPECT_EQ(summary["wifi"]["clusters_folded"], 4 * on_floor);
  // The server's own clusters are off: the heatmap starts from the observed crowd only, and it
  // rises again at the first update period.
  const auto timeline = split_lines(read_file(dir_ / "run" / "timeline.csv"));
  ASSERT_EQ(timeline.size(), 47u);  // header, steps 0..45
  EXPECT_GT(std::stod(split_csv(timeline[1])[3]), 0.0);
  EXPECT_GT(std::stod(split_csv(timeline[16])[3]), std::stod(split_csv(timeline[15])[3]));

  // Privacy: the wire carries keyed hashes only, and no raw id is anywhere we wrote.
  const std::set<std::string> ids = listener.ids();
  ASSERT_FALSE(ids.empty());
  for (const auto& id : ids) EXPECT_TRUE(std::regex_match(id, std::regex("[0-9a-f]{32}"))) << id;
  std::string everything;
  for (const auto& e : fs::recursive_directory_iterator(dir_)) {
    if (e.is_regular_file() && e.path() != recording) everything += read_file(e.path());
  }
  for (const auto& mac : macs) {
    std::string bare = mac;
    std::erase(bare, ':');
    ASSERT_EQ(everything.find(mac), std::string::npos) << "a raw id was written out";
    ASSERT_EQ(everything.find(bare), std::string::npos) << "a raw id was written out";
    ASSERT_FALSE(ids.count(mac));
  }
}

TEST_F(WifiE2e, HostileClusterSamplesAreDroppedAndCounted) {
  ShmGuard shm;
  const std::string d = std::to_string(domain_ + 1);
  auto server = start("server", {bin("railsan-server"), "--domain", d, "--map", default_map(), "--out",
                                 (dir_ / "run").string(), "--agents", "1", "--episodes", "1", "--crowd", "wifi",
                                 "--frame-every", "0", "--set", "episode.max_steps=30", "--set", "episode.goal_clean_fraction=1",
                                 "--join-timeout", join_timeout()});
  std::unique_ptr<Process> agent;
  {
    dds::Node node(domain_ + 1, "wifi-test-intruder", [](const std::string&) {});
    dds::Writer<dds::topics::Clusters> w(node);
    auto cluster = [](double x, double y, std::uint32_t people) {
      msg::ObservedCluster c;
      c.x_m(x);
      c.y_m(y);
      c.radius_m(3.0);
      c.people(people);
      return c;
    };
    msg::ClusterObservation o;
    o.seq(5);
    o.clusters({cluster(50.5, 50.5, 4), cluster(std::nan(""), 50.5, 4), cluster(60.5, 50.5, 0),
                cluster(-10.0, 50.5, 3), cluster(4.5, 60.5, 2)});  // good, NaN, nobody, off the map, on the ticket offices
    // Both samples go in while the server still waits for its agent: the episode, and with it the
    // summary's accounting, cannot end before the stale one is counted (a greedy episode of 30
    // steps takes a few tenths of a second, less than a second sample's round trip under load).
    ASSERT_TRUE(eventually([&] { return w.matched() >= 1; }, 10s));
    w.write(o);
    ASSERT_TRUE(w.flush(5000));  // delivered before the next one replaces it (writer depth 1)
    o.seq(3);                    // stale: older than the one the server holds
    w.write(o);
    ASSERT_TRUE(w.flush(5000));
    EXPECT_FALSE(contains(dir_ / "server.log", "starts with agents")) << "the episode began before its agent was started";
    agent = start("agent", {bin("railsan-agent"), "--id", "0", "--domain", d, "--policy", "greedy"});
    ASSERT_TRUE(server->wait_for(60s));
    ASSERT_TRUE(agent->wait_for(10s));
  }
  EXPECT_EQ(server->status(), 0) << read_file(dir_ / "server.log");
  const auto summary = nlohmann::json::parse(read_file(dir_ / "run" / "summary.json"));
  const auto& w = summary["wifi"];
  EXPECT_EQ(w["samples"], 2);
  EXPECT_EQ(w["observations"], 1);
  EXPECT_EQ(w["rejected"]["stale"], 1);
  EXPECT_EQ(w["rejected"]["bad_cluster"], 2);
  EXPECT_EQ(w["rejected"]["off_the_floor"], 2);
  EXPECT_EQ(w["updates_folded"], 3);  // steps 0, 15, 30
  EXPECT_EQ(w["clusters_folded"], 3);
}

// `railsan run --crowd wifi`: the launcher starts railsan-wifi beside the server and the agents,
// the run folder gets the replay's accounting, and nothing is left running afterwards.
TEST_F(WifiE2e, TheLauncherRunsAReplayBesideTheTeam) {
  ShmGuard shm;
  const fs::path sample = fs::path(RAILSAN_SOURCE_DATA_DIR) / "maps" / "termini" / "wifi-sample.csv";
  const std::size_t data_lines = split_lines(read_file(sample)).size() - 1;
  const fs::path run_dir = dir_ / "run";
  auto run = start("run", {bin("railsan"), "run", "--crowd", "wifi", "--wifi", sample.string(), "--wifi-speed", "0",
                           "--robots", "2", "--policy", "greedy", "--episodes", "1", "--set", "episode.max_steps=40",
                           "--frame-every", "0", "--no-progress", "--domain", std::to_string(domain_ + 2), "--out",
                           run_dir.string()});
  ASSERT_TRUE(run->wait_for(90s));
  ASSERT_EQ(run->status(), 0) << read_file(dir_ / "run.log") << read_file(run_dir / "logs" / "wifi.log");

  const auto report = nlohmann::json::parse(read_file(run_dir / "wifi.json"));
  EXPECT_EQ(report["read"], data_lines);
  EXPECT_EQ(report["read"].get<std::uint64_t>(),
            report["used"].get<std::uint64_t>() + report["rejected_total"].get<std::uint64_t>());
  // 5 minutes of sightings at 15 s an update: 20 or 21 updates, whichever the first timestamp gives.
  EXPECT_GE(report["updates"].get<int>(), 20);
  EXPECT_LE(report["updates"].get<int>(), 21);

  const auto summary = nlohmann::json::parse(read_file(run_dir / "summary.json"));
  EXPECT_EQ(summary["crowd"], "wifi");
  EXPECT_GE(summary["wifi"]["observations"].get<int>(), 1);
  EXPECT_EQ(summary["wifi"]["updates_folded"], 3);  // steps 0, 15 and 30 of 40
  EXPECT_GT(summary["wifi"]["clusters_folded"].get<int>(), 0);
  EXPECT_TRUE(contains(run_dir / "logs" / "wifi.log", "update"));

  // Every process the run started has ended (the launcher too): none still names the run folder.
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string pid = e.path().filename().string();
    if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
    std::string cmdline = read_file(e.path() / "cmdline");
    std::replace(cmdline.begin(), cmdline.end(), '\0', ' ');
    EXPECT_EQ(cmdline.find(run_dir.string()), std::string::npos) << "still running: " << cmdline;
    EXPECT_EQ(cmdline.find(" --domain " + std::to_string(domain_ + 2) + " "), std::string::npos) << "still running: " << cmdline;
  }
}

// Issue 16 item 7: at the end of a run railsan-wifi, still replaying, read on to the end of its
// input after the launcher's SIGINT (5 s on 50 MB), was killed, and the run folder lost wifi.json.
// Now it stops at once, and wifi.json says how far it got.
TEST_F(WifiE2e, TheRunEndingMidReplayStopsTheReplayAndKeepsItsAccounting) {
  ShmGuard shm;
  // The shipped sample (5 minutes from 8:00), then a million more sightings at 8:06 from its own
  // positions: 15x, the replay would take 20 s and more; the run is over in a few.
  const fs::path sample = fs::path(RAILSAN_SOURCE_DATA_DIR) / "maps" / "termini" / "wifi-sample.csv";
  const auto lines = split_lines(read_file(sample));
  const fs::path recording = dir_ / "long.csv";
  std::uint64_t records = 0;
  {
    std::ofstream o(recording);
    for (const auto& l : lines) o << l << "\n";
    records = lines.size() - 1;
    for (std::uint64_t k = 0; k < 1000000; ++k, ++records) {
      const auto f = split_csv(lines[1 + k % (lines.size() - 1)]);
      char time[16];
      std::snprintf(time, sizeof time, "29160.%03u", static_cast<unsigned>(k % 1000));
      o << time << ",late-" << k << "," << f.at(2) << "," << f.at(3) << "," << f.at(4) << "\n";
    }
  }
  const fs::path run_dir = dir_ / "run";
  auto run = start("run", {bin("railsan"), "run", "--crowd", "wifi", "--wifi", recording.string(), "--wifi-speed", "15",
                           "--robots", "1", "--policy", "greedy", "--episodes", "1", "--set", "episode.max_steps=20",
                           "--frame-every", "0", "--no-progress", "--domain", std::to_string(domain_ + 7), "--out",
                           run_dir.string()});
  ASSERT_TRUE(run->wait_for(60s));
  const std::string console = read_file(dir_ / "run.log");
  EXPECT_EQ(run->status(), 0) << console;
  EXPECT_EQ(console.find("did not stop"), std::string::npos) << console;
  ASSERT_TRUE(fs::exists(run_dir / "wifi.json")) << console;
  const auto report = nlohmann::json::parse(read_file(run_dir / "wifi.json"));
  EXPECT_EQ(report.value("stopped", false), true) << report.dump();
  EXPECT_LT(report["read"].get<std::uint64_t>(), records);
  EXPECT_GT(report["updates"].get<std::uint64_t>(), 0u);
  std::uint64_t by_reason = 0;
  for (const auto& [why, n] : report["rejected"].items()) by_reason += n.get<std::uint64_t>();
  EXPECT_EQ(report["read"].get<std::uint64_t>(), report["used"].get<std::uint64_t>() + by_reason);
}

// Issue 16 item 8: a recording with nothing usable in it (empty, an unknown header, every record
// rejected) made `railsan run` wait for its join timeout (60 s) and exit 0, with the reason only in
// logs/server.log. Now railsan-wifi fails at once, and the run stops with its reason on the console.
TEST_F(WifiE2e, AnUnusableRecordingFailsTheRunAtOnceWithItsReason) {
  ShmGuard shm;
  struct Bad {
    std::string file, text, reason;
  };
  const std::vector<Bad> bad{
      {"empty.csv", "", "no usable record (read 0, used 0, rejected 0)"},
      {"header.csv", "time,id,x,y\n1,02:00:00:00:00:01,1,1\n", "header.csv:1: the CSV header has no column 'timestamp', 'accuracy'"},
      {"outside.csv", "timestamp,id,x,y,accuracy\n1,02:00:00:00:00:01,-500,1,3\n2,02:00:00:00:00:02,-500,1,3\n",
       "rejected 2 (outside_station 2)"}};
  int k = 0;
  for (const Bad& b : bad) {
    const fs::path recording = dir_ / b.file;
    std::ofstream(recording) << b.text;
    const fs::path run_dir = dir_ / ("run-" + std::to_string(k));
    auto run = start("run-" + std::to_string(k),
                     {bin("railsan"), "run", "--crowd", "wifi", "--wifi", recording.string(), "--robots", "1", "--policy", "greedy",
                      "--episodes", "1", "--frame-every", "0", "--no-progress", "--domain", std::to_string(domain_ + 3 + k),
                      "--out", run_dir.string()});
    // Well under the server's 60 s wait for a first update, which the run used to sit through.
    ASSERT_TRUE(run->wait_for(40s)) << b.file << ": the run did not end";
    const std::string console = read_file(dir_ / ("run-" + std::to_string(k) + ".log"));
    EXPECT_NE(run->status(), 0) << b.file << "\n" << console;
    EXPECT_NE(console.find("railsan-wifi ended"), std::string::npos) << console;
    EXPECT_NE(console.find(recording.string()), std::string::npos) << console;
    EXPECT_NE(console.find(b.reason), std::string::npos) << b.reason << " not in\n" << console;
    EXPECT_EQ(console.find("02:00:00:00:00:0"), std::string::npos) << "a raw id on the console";
    ++k;
  }
}

}  // namespace
}  // namespace railsan::test
