// `railsan run` over DDS with the options it passes on to its children changed from their defaults:
// each real railsan-server and railsan-agent is started with them (logs/commands.txt holds each
// command line) and plays by them (summary.json, the frames, the episodes).
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "process_support.h"

namespace railsan::test {
namespace {
namespace fs = std::filesystem;

// The words of one line of logs/commands.txt (none of this test's words needs quoting).
std::vector<std::string> words(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

// The value after `name` in a command line ("" when the option is not there).
std::string value_of(const std::vector<std::string>& argv, const std::string& name) {
  const auto at = std::find(argv.begin(), argv.end(), name);
  return at == argv.end() || at + 1 == argv.end() ? "" : *(at + 1);
}

TEST(RunChildren, EachChildIsStartedWithTheRunsOptionsAndPlaysByThem) {
  ShmGuard guard;
  ScratchDir dir("railsan_run_children");
  const fs::path out = dir / "run";
  const int domain = test_domain(3);
  const std::string d = std::to_string(domain);
  {
    Process run({bin("railsan"), "run", "--robots", "2", "--policy", "random", "--episodes", "2", "--seed", "4242",
                 "--frame-every", "5", "--cell-px", "2", "--mode", "realtime", "--tick-ms", "30", "--action-timeout-ms",
                 "1500", "--transport", "udp", "--domain", d, "--set", "episode.max_steps=12", "--set",
                 "episode.goal_clean_fraction=1", "--no-progress", "--out", out.string()},
                dir / "stdout", dir / "stderr");
    ASSERT_TRUE(run.wait_for(std::chrono::seconds(90))) << read_file(dir / "stderr");
    ASSERT_EQ(run.status(), 0) << read_file(dir / "stderr");
  }

  // What each child was started with: the udp profile, the run's domain, and the values asked for.
  const auto lines = split_lines(read_file(out / "logs" / "commands.txt"));
  ASSERT_EQ(lines.size(), 3u) << read_file(out / "logs" / "commands.txt");
  const std::string profile =
      "FASTRTPS_DEFAULT_PROFILES_FILE=" + std::string(RAILSAN_SOURCE_DATA_DIR) + "/deploy/fastdds/udp.xml";
  const auto server = words(lines[0]);
  ASSERT_GE(server.size(), 2u);
  EXPECT_EQ(server[0], profile);
  EXPECT_EQ(server[1], bin("railsan-server"));
  for (const auto& [name, value] : std::vector<std::pair<std::string, std::string>>{
           {"--domain", d}, {"--agents", "2"}, {"--episodes", "2"}, {"--seed", "4242"}, {"--frame-every", "5"},
           {"--cell-px", "2"}, {"--mode", "realtime"}, {"--tick-ms", "30"}, {"--action-timeout-ms", "1500"},
           {"--out", out.string()}}) {
    EXPECT_EQ(value_of(server, name), value) << name << " in " << lines[0];
  }
  for (int k = 0; k < 2; ++k) {
    const auto agent = words(lines[static_cast<std::size_t>(1 + k)]);
    ASSERT_GE(agent.size(), 2u);
    EXPECT_EQ(agent[0], profile);
    EXPECT_EQ(agent[1], bin("railsan-agent"));
    EXPECT_EQ(value_of(agent, "--id"), std::to_string(k));
    EXPECT_EQ(value_of(agent, "--domain"), d);
    EXPECT_EQ(value_of(agent, "--policy"), "random");
  }

  // What the server played: its summary, and a frame at steps 0, 5, 10 and the last (12) of each episode.
  const auto summary = nlohmann::json::parse(read_file(out / "summary.json"));
  EXPECT_EQ(summary["seed"], 4242);
  EXPECT_EQ(summary["mode"], "realtime");
  EXPECT_EQ(summary["domain"], domain);
  EXPECT_EQ(summary["episodes_completed"], 2);
  std::set<std::string> frames;
  for (const auto& f : fs::directory_iterator(out / "frames")) frames.insert(f.path().filename().string());
  const std::set<std::string> expected_frames{"ep0001_step0000.png", "ep0001_step0005.png", "ep0001_step0010.png",
                                              "ep0001_step0012.png", "ep0002_step0000.png", "ep0002_step0005.png",
                                              "ep0002_step0010.png", "ep0002_step0012.png"};
  EXPECT_EQ(frames, expected_frames);
  // Every robot joined with the policy its agent was given.
  const std::string server_log = read_file(out / "logs" / "server.log");
  for (int k = 0; k < 2; ++k) {
    EXPECT_NE(server_log.find("agent " + std::to_string(k) + " joined (policy random"), std::string::npos) << server_log;
  }
  EXPECT_NE(server_log.find("domain " + d + ", realtime mode"), std::string::npos) << server_log;
}

}  // namespace
}  // namespace railsan::test
