// `railsan` as a user runs it: the real binary, its run folder, its errors and Ctrl-C.
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "scratch_dir.h"
#include "time_scale.h"

namespace {
namespace fs = std::filesystem;

const std::string kRailsan = std::string(RAILSAN_BIN_DIR) + "/railsan";

struct Result {
  int code;
  std::string out;
  std::string err;
};

std::string slurp(const fs::path& p) { return railsan::test::read_file(p); }
std::vector<std::string> lines(const std::string& text) { return railsan::test::split_lines(text); }
std::vector<std::string> split(const std::string& line) { return railsan::test::split_csv(line); }

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    scratch_ = std::make_unique<railsan::test::ScratchDir>("railsan_cli");
    dir_ = scratch_->path();
  }
  void TearDown() override { scratch_.reset(); }

  Result run(const std::string& args) {
    const fs::path out = dir_ / "stdout", err = dir_ / "stderr";
    const std::string cmd = kRailsan + " " + args + " >" + out.string() + " 2>" + err.string() + " </dev/null";
    const int status = std::system(cmd.c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(out), slurp(err)};
  }
  std::unique_ptr<railsan::test::ScratchDir> scratch_;
  fs::path dir_;
};

TEST_F(Cli, HelpListsTheCommands) {
  const Result r = run("--help");
  EXPECT_EQ(r.code, 0);
  for (const char* word : {"run", "panel", "config", "map", "--log-level"}) EXPECT_NE(r.out.find(word), std::string::npos) << word;
  EXPECT_EQ(run("run --help").code, 0);
  EXPECT_NE(run("frobnicate").code, 0);
}

TEST_F(Cli, RunWritesAConsistentRunFolder) {
  const fs::path out = dir_ / "run";
  const Result r = run("run --robots 3 --episodes 2 --seed 5 --frame-every 0 --no-progress --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;

  const auto episodes = lines(slurp(out / "episodes.csv"));
  ASSERT_EQ(episodes.size(), 3u);
  EXPECT_EQ(episodes[0], "episode,seed,robots,policy,steps,reached_goal,clean_fraction,priority_left,total_reward");
  const auto steps = lines(slurp(out / "steps.csv"));
  const auto timeline = lines(slurp(out / "timeline.csv"));

  std::map<int, double> reward_from_steps;
  for (std::size_t i = 1; i < steps.size(); ++i) {
    const auto f = split(steps[i]);
    ASSERT_EQ(f.size(), 12u);
    reward_from_steps[std::stoi(f[0])] += std::stod(f[8]);
  }
  std::size_t expected_step_rows = 0, expected_timeline_rows = 0;
  for (std::size_t i = 1; i < episodes.size(); ++i) {
    const auto f = split(episodes[i]);
    const int episode = std::stoi(f[0]), n = std::stoi(f[4]);
    EXPECT_EQ(f[2], "3");
    EXPECT_EQ(f[3], "greedy");
    EXPECT_GT(n, 0);
    EXPECT_LE(n, 400);
    expected_step_rows += static_cast<std::size_t>(n) * 3;
    expected_timeline_rows += static_cast<std::size_t>(n) + 1;
    // The episode's total reward is the sum of its agents' step rewards (an independent route).
    EXPECT_NEAR(std::stod(f[8]), reward_from_steps[episode], 1e-3 * (1 + n));
    // Two frames per episode with --frame-every 0: the first and the last.
    EXPECT_TRUE(fs::exists(out / "frames" / ("ep000" + f[0] + "_step0000.png")));
  }
  EXPECT_EQ(steps.size() - 1, expected_step_rows);
  EXPECT_EQ(timeline.size() - 1, expected_timeline_rows);
  EXPECT_EQ(std::distance(fs::directory_iterator(out / "frames"), fs::directory_iterator{}), 4);
  // The last timeline row of an episode is its final state.
  EXPECT_EQ(split(timeline.back())[2], split(episodes.back())[6]);

  const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
  EXPECT_EQ(summary["robots"], 3);
  EXPECT_EQ(summary["episodes_completed"], 2);
  EXPECT_EQ(summary["interrupted"], false);
  EXPECT_NE(summary["config_yaml"].get<std::string>().find("period_steps"), std::string::npos);
  // The aggregate's spread of the steps, by hand from episodes.csv: for two figures a and b the
  // sample std is |a - b| / sqrt(2), and the mean's 95% interval is t(0.975, 1) = 12.706 times
  // std / sqrt(2), i.e. 12.706 |a - b| / 2.
  const double a = std::stod(split(episodes[1])[4]), b = std::stod(split(episodes[2])[4]);
  const auto& agg_steps = summary["aggregate"]["steps"];
  EXPECT_DOUBLE_EQ(agg_steps["mean"].get<double>(), (a + b) / 2);
  EXPECT_NEAR(agg_steps["std"].get<double>(), std::abs(a - b) / std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(agg_steps["ci95"].get<double>(), 12.706 * std::abs(a - b) / 2, 1e-9);
  EXPECT_EQ(agg_steps["n"], 2);
}

TEST_F(Cli, SameSeedSameResultsAcrossProcesses) {
  // 100 steps: the default policy's robots act (no training step: learning starts after 1000
  // transitions) as in a full episode, in a quarter of the time.
  const std::string common = " --robots 4 --episodes 1 --seed 77 --set episode.max_steps=100 --frame-every 0 --no-progress --out ";
  ASSERT_EQ(run("run" + common + (dir_ / "a").string()).code, 0);
  ASSERT_EQ(run("run" + common + (dir_ / "b").string()).code, 0);
  EXPECT_EQ(slurp(dir_ / "a" / "steps.csv"), slurp(dir_ / "b" / "steps.csv"));
  EXPECT_EQ(slurp(dir_ / "a" / "episodes.csv"), slurp(dir_ / "b" / "episodes.csv"));
  ASSERT_EQ(run("run --robots 4 --episodes 1 --seed 78 --set episode.max_steps=100 --frame-every 0 --no-progress --out " +
                (dir_ / "c").string()).code, 0);
  EXPECT_NE(slurp(dir_ / "a" / "steps.csv"), slurp(dir_ / "c" / "steps.csv"));
}

TEST_F(Cli, ABadMapIsOneErrorLineNamingTheFile) {
  const Result r = run("run --map /no/such/station.yaml --out " + (dir_ / "x").string());
  EXPECT_EQ(r.code, 1);
  const auto err = lines(r.err);
  ASSERT_EQ(err.size(), 1u) << r.err;
  EXPECT_NE(err[0].find("/no/such/station.yaml"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir_ / "x"));  // nothing created for a run that could not start
}

// Issue 16 item 13: "--robots 2: the map has only 1 free cells".
TEST_F(Cli, MoreRobotsThanFreeCellsSaysHowManyThereAre) {
  {
    std::ofstream pgm(dir_ / "one.pgm", std::ios::binary);
    pgm << "P5\n3 1\n255\n" << std::string("\x00\xfe\x00", 3);
  }
  std::ofstream(dir_ / "one.yaml") << "image: one.pgm\nresolution: 1.0\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
                                      "occupied_thresh: 0.65\nfree_thresh: 0.196\n";
  const Result r = run("run --runtime in-process --robots 2 --map " + (dir_ / "one.yaml").string() + " --out " + (dir_ / "x").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("--robots 2: the map has only 1 free cell\n"), std::string::npos) << r.err;
}

TEST_F(Cli, ABadConfigValueIsNamed) {
  const Result r = run("run --set spreading.sigma_cells=-1 --out " + (dir_ / "x").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("spreading.sigma_cells"), std::string::npos) << r.err;
  const fs::path cfg = dir_ / "bad.yaml";
  std::ofstream(cfg) << "spreading:\n  sigmaa_cells: 1\n";
  const Result r2 = run("config --config " + cfg.string());
  EXPECT_EQ(r2.code, 1);
  EXPECT_NE(r2.err.find("sigmaa_cells"), std::string::npos) << r2.err;
  EXPECT_NE(r2.err.find(cfg.string()), std::string::npos) << r2.err;
}

TEST_F(Cli, ConfigOutputReadsBackToItself) {
  const Result r = run("config --set spreading.period_steps=5 --set crowd.moving=true");
  ASSERT_EQ(r.code, 0) << r.err;
  const fs::path cfg = dir_ / "dumped.yaml";
  std::ofstream(cfg) << r.out;
  const Result again = run("config --config " + cfg.string());
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(again.out, r.out);
  EXPECT_NE(r.out.find("period_steps: 5"), std::string::npos);
}

TEST_F(Cli, AnExistingRunIsNotOverwrittenWithoutForce) {
  const fs::path out = dir_ / "run";
  const std::string args = "run --robots 2 --episodes 1 --set episode.max_steps=50 --frame-every 0 --no-progress --out " + out.string();
  ASSERT_EQ(run(args).code, 0);
  const std::string before = slurp(out / "episodes.csv");
  const Result again = run(args + " --seed 9");
  EXPECT_EQ(again.code, 1);
  EXPECT_NE(again.err.find("--force"), std::string::npos);
  EXPECT_EQ(slurp(out / "episodes.csv"), before);
  EXPECT_EQ(run(args + " --seed 9 --force").code, 0);
  EXPECT_NE(slurp(out / "episodes.csv"), before);
}

TEST_F(Cli, CtrlCStopsCleanlyAndKeepsFinishedEpisodes) {
  const fs::path out = dir_ / "run";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string o = out.string();
    execl(kRailsan.c_str(), "railsan", "run", "--robots", "8", "--episodes", "100000", "--set", "episode.max_steps=60",
          "--frame-every", "0", "--no-progress", "--log-level", "warn", "--out", o.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // Wait until at least one episode is on disk (60 steps of eight learning agents: a few seconds
  // in the Release build), at most 60 s (times RAILSAN_TEST_TIME_SCALE).
  const auto deadline = std::chrono::steady_clock::now() + railsan::test::scaled(std::chrono::seconds(60));
  while (lines(slurp(out / "episodes.csv")).size() < 2 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  kill(pid, SIGINT);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
  EXPECT_EQ(summary["interrupted"], true);
  const auto rows = lines(slurp(out / "episodes.csv")).size() - 1;
  EXPECT_GE(rows, 1u);
  EXPECT_EQ(summary["episodes_completed"], rows);
}

// --domain naming a domain something on this host already uses: the run goes on (it may be meant),
// with a warning that two runs on one domain mix. "In use" is made here by holding the domain's
// first UDP metatraffic port, 7400 + 250 d + 10.
TEST_F(Cli, ABusyDomainGivenByHandIsWarnedAbout) {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(fd, 0);
  int domain = -1;
  for (int d = 150; d < 232 && domain < 0; ++d) {
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_ANY);
    addr.sin_port = htons(static_cast<std::uint16_t>(7400 + 250 * d + 10));
    if (bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0) domain = d;
  }
  ASSERT_GE(domain, 0);
  const Result r = run("run --robots 1 --policy greedy --episodes 1 --set episode.max_steps=5 --frame-every 0 "
                       "--no-progress --domain " + std::to_string(domain) + " --out " + (dir_ / "run").string());
  close(fd);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("DDS domain " + std::to_string(domain) + " is already in use"), std::string::npos) << r.err;
  const auto summary = nlohmann::json::parse(slurp(dir_ / "run" / "summary.json"));
  EXPECT_EQ(summary["domain"], domain);
  EXPECT_EQ(summary["episodes_completed"], 1);
  // Without --domain, nothing to warn about: a free one is picked.
  const Result free_run = run("run --robots 1 --policy greedy --episodes 1 --set episode.max_steps=5 --frame-every 0 "
                              "--no-progress --out " + (dir_ / "run2").string());
  EXPECT_EQ(free_run.code, 0) << free_run.err;
  EXPECT_EQ(free_run.err.find("already in use"), std::string::npos) << free_run.err;
}

TEST_F(Cli, WhenEveryAgentFailsTheRunStopsAtOnceAndSaysSo) {
  // A copy of railsan and railsan-server beside an agent that cannot start (it exits with 3).
  const fs::path bin = dir_ / "bin";
  fs::create_directories(bin);
  fs::copy_file(kRailsan, bin / "railsan");
  fs::copy_file(std::string(RAILSAN_BIN_DIR) + "/railsan-server", bin / "railsan-server");
  std::ofstream(bin / "railsan-agent") << "#!/bin/sh\necho 'agent: cannot start' >&2\nexit 3\n";
  fs::permissions(bin / "railsan-agent", fs::perms::owner_all);
  const auto started = std::chrono::steady_clock::now();
  const std::string cmd = (bin / "railsan").string() + " run --robots 2 --no-progress --out " + (dir_ / "run").string() +
                          " >" + (dir_ / "out").string() + " 2>" + (dir_ / "err").string();
  const int status = std::system(cmd.c_str());
  const auto seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  EXPECT_EQ(WEXITSTATUS(status), 1);
  EXPECT_LT(seconds, 30.0);  // not the server's 60 s join timeout
  const std::string err = slurp(dir_ / "err");
  EXPECT_NE(err.find("every railsan-agent failed"), std::string::npos) << err;
  EXPECT_NE(err.find("agent: cannot start"), std::string::npos) << err;
}

// --policy auto is the shipped team, --policy dqn fresh learners unless --team names one (README,
// docs/learning.md); what each agent starts from is in its log.
TEST_F(Cli, PolicyAutoStartsFromTheShippedTeamAndDqnFromFreshLearners) {
  const std::string shipped = std::string(RAILSAN_SOURCE_DATA_DIR) + "/teams/termini-fast-2r";
  const std::string common = " --robots 2 --episodes 1 --set episode.max_steps=3 --no-progress --force --out ";
  const auto loaded = [&](const std::string& run_dir, int k) {
    const std::string log = slurp(dir_ / run_dir / "logs" / ("agent-" + std::to_string(k) + ".log"));
    const std::string line = "agent " + std::to_string(k) + ": loaded " + shipped + "/agent-" + std::to_string(k) + ".ckpt";
    return std::make_pair(log.find(line) != std::string::npos, log.find(": loaded ") != std::string::npos);
  };
  ASSERT_EQ(run("run --policy auto" + common + (dir_ / "auto").string()).code, 0);
  ASSERT_EQ(run("run --policy dqn" + common + (dir_ / "dqn").string()).code, 0);
  ASSERT_EQ(run("run --policy dqn --team " + shipped + common + (dir_ / "team").string()).code, 0);
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(loaded("auto", k), std::make_pair(true, true)) << "auto: robot " << k << " from the shipped team";
    EXPECT_EQ(loaded("dqn", k), std::make_pair(false, false)) << "dqn: robot " << k << " a fresh learner";
    EXPECT_EQ(loaded("team", k), std::make_pair(true, true)) << "dqn --team: robot " << k << " from that team";
  }
  const std::string help = run("run --help").out;
  EXPECT_NE(help.find("fresh, untrained learners (--policy dqn)"), std::string::npos) << help;
}

TEST_F(Cli, PanelPutsTeamsSideBySide) {
  const fs::path png = dir_ / "panel.png";
  const Result r = run("panel --robots 0,2,8 --steps 20 --cell-px 2 --out " + png.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const cv::Mat img = cv::imread(png.string());
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 3 * 172 * 2 + 2 * 6);
  EXPECT_EQ(img.rows, 100 * 2 + 26);
}

TEST_F(Cli, MapCheckPrintsTheStation) {
  const Result r = run("map");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("100 rows x 172 cols"), std::string::npos) << r.out;
}

}  // namespace
