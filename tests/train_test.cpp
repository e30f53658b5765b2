// `railsan train`, `railsan eval` and `railsan team` over real railsan-server / railsan-agent
// processes: checkpoints written and resumed exactly (the resumed run equals an uninterrupted one,
// step for step), telemetry rows for every robot and episode, evaluation that neither explores nor
// changes a checkpoint, and clear refusals of missing, corrupt or mismatched teams.
#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <map>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "process_support.h"

namespace railsan::test {
namespace {
namespace fs = std::filesystem;

class Train : public ::testing::Test {
 protected:
  void SetUp() override {
    scratch_ = std::make_unique<ScratchDir>("railsan_train");
    dir_ = scratch_->path();
  }
  // Runs `railsan <args>` with the test's domain and short episodes; returns the exit status.
  int railsan(const std::string& args, const std::string& name) {
    const std::string cmd = bin("railsan") + " " + args + " --domain " + std::to_string(domain_) +
                            " --set episode.max_steps=120 --no-progress --log-level warn 2>" + (dir_ / (name + ".err")).string();
    const int status = std::system(cmd.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  std::string err(const std::string& name) { return read_file(dir_ / (name + ".err")); }
  // Rows of a run's CSV file for one episode, without the header.
  std::vector<std::string> rows_of_episode(const fs::path& csv, const std::string& episode) {
    std::vector<std::string> out;
    const auto lines = split_lines(read_file(csv));
    for (std::size_t i = 1; i < lines.size(); ++i)
      if (split_csv(lines[i])[0] == episode) out.push_back(lines[i]);
    return out;
  }

  std::unique_ptr<ScratchDir> scratch_;
  fs::path dir_;
  int domain_ = test_domain(40);
};

const std::string kTeam = " --robots 2 --dqn-preset small --seed 5 ";

TEST_F(Train, ResumingFromCheckpointsEqualsTrainingWithoutAStop) {
  ShmGuard shm;
  const std::string team = (dir_ / "team").string(), whole = (dir_ / "whole").string();
  ASSERT_EQ(railsan("train" + kTeam + "--episodes 2 --save-replay --team " + team + " --out " + (dir_ / "r1").string(), "r1"), 0)
      << err("r1");
  for (const char* f : {"agent-0.ckpt", "agent-1.ckpt", "agent-0.replay", "agent-1.replay", "team.json"})
    EXPECT_TRUE(fs::exists(dir_ / "team" / f)) << f;
  const auto t = nlohmann::json::parse(read_file(dir_ / "team" / "team.json"));
  EXPECT_EQ(t["episodes"], 2);
  EXPECT_EQ(t["robots"], 2);
  EXPECT_EQ(t["preset"], "small");

  // The second call resumes: episode 3, from the saved learners and replay buffers...
  ASSERT_EQ(railsan("train" + kTeam + "--episodes 1 --save-replay --team " + team + " --out " + (dir_ / "r2").string(), "r2"), 0)
      << err("r2");
  for (const auto& line : split_lines(read_file(dir_ / "r2" / "telemetry.csv"))) {
    if (line.rfind("3,", 0) == 0) {
      EXPECT_EQ(split_csv(line)[7], "360") << "the counters went on from 240: " << line;
    }
  }
  const auto resumed = rows_of_episode(dir_ / "r2" / "steps.csv", "3");
  EXPECT_EQ(resumed.size(), 2u * 120u);
  EXPECT_TRUE(rows_of_episode(dir_ / "r2" / "steps.csv", "1").empty());
  EXPECT_EQ(nlohmann::json::parse(read_file(dir_ / "team" / "team.json"))["episodes"], 3);

  // ...and plays it exactly as a team trained three episodes without a stop.
  ASSERT_EQ(railsan("train" + kTeam + "--episodes 3 --team " + whole + " --out " + (dir_ / "r3").string(), "r3"), 0)
      << err("r3");
  const auto straight = rows_of_episode(dir_ / "r3" / "steps.csv", "3");
  ASSERT_EQ(straight.size(), resumed.size());
  EXPECT_EQ(resumed, straight);
  EXPECT_EQ(rows_of_episode(dir_ / "r3" / "steps.csv", "2"), rows_of_episode(dir_ / "r1" / "steps.csv", "2"));

  // Telemetry: one row per robot and episode, with the counters the learners really have.
  const auto tel = split_lines(read_file(dir_ / "r3" / "telemetry.csv"));
  ASSERT_EQ(tel.size(), 1u + 3u * 2u);
  EXPECT_EQ(tel[0], "episode,agent_id,steps,episode_return,epsilon,loss,mean_q,env_steps,train_steps");
  std::map<std::pair<std::string, std::string>, std::vector<std::string>> by;
  for (std::size_t i = 1; i < tel.size(); ++i) {
    const auto f = split_csv(tel[i]);
    by[{f[0], f[1]}] = f;
  }
  ASSERT_EQ(by.size(), 6u);
  for (const std::string agent : {"0", "1"}) {
    const auto& last = by.at({"3", agent});
    EXPECT_EQ(last[2], "120");
    EXPECT_EQ(last[7], "360");  // 3 episodes x 120 steps
    // small preset: training steps at transitions 200, 204, ..., 360 (learn_start 200, every 4): 41.
    EXPECT_EQ(last[8], "41");
    EXPECT_FALSE(last[5].empty());  // a loss, since it trained
    EXPECT_TRUE(by.at({"1", agent})[5].empty());  // no training yet in episode 1: no loss
  }
  const std::string png = read_file(dir_ / "r3" / "learning_curve.png");
  ASSERT_GT(png.size(), 1000u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  EXPECT_TRUE(fs::exists(dir_ / "whole" / "agent-1.ckpt"));
  EXPECT_FALSE(fs::exists(dir_ / "whole" / "agent-1.replay"));  // only with --save-replay
}

TEST_F(Train, EvaluationIsGreedyAndLeavesTheCheckpointsAlone) {
  ShmGuard shm;
  const std::string team = (dir_ / "team").string();
  ASSERT_EQ(railsan("train" + kTeam + "--episodes 2 --team " + team + " --out " + (dir_ / "r1").string(), "r1"), 0) << err("r1");
  const std::string before = read_file(dir_ / "team" / "agent-0.ckpt");
  ASSERT_EQ(railsan("eval" + kTeam + "--episodes 1 --team " + team + " --out " + (dir_ / "ev").string(), "ev"), 0) << err("ev");
  EXPECT_EQ(read_file(dir_ / "team" / "agent-0.ckpt"), before);
  const auto tel = split_lines(read_file(dir_ / "ev" / "telemetry.csv"));
  ASSERT_EQ(tel.size(), 3u);
  for (std::size_t i = 1; i < tel.size(); ++i) {
    const auto f = split_csv(tel[i]);
    EXPECT_EQ(f[4], "0") << tel[i];    // epsilon 0: no exploration
    EXPECT_EQ(f[7], "240") << tel[i];  // the counters stay where training left them
  }
  // Greedy from the same checkpoint on the same seed: the same episode twice.
  ASSERT_EQ(railsan("eval" + kTeam + "--episodes 1 --team " + team + " --out " + (dir_ / "ev2").string(), "ev2"), 0);
  EXPECT_EQ(read_file(dir_ / "ev2" / "steps.csv"), read_file(dir_ / "ev" / "steps.csv"));
}

TEST_F(Train, MissingCorruptOrMismatchedTeamsAreRefusedBeforeAnythingStarts) {
  ShmGuard shm;
  const std::string team = (dir_ / "team").string();
  EXPECT_EQ(railsan("eval" + kTeam + "--team " + team + " --out " + (dir_ / "e0").string(), "e0"), 1);
  EXPECT_NE(err("e0").find("agent-0.ckpt"), std::string::npos) << err("e0");
  EXPECT_FALSE(fs::exists(dir_ / "e0" / "logs"));  // refused before any process started

  ASSERT_EQ(railsan("train" + kTeam + "--episodes 1 --team " + team + " --out " + (dir_ / "r1").string(), "r1"), 0) << err("r1");
  // An existing run folder is refused before anything starts, and the team's count stays right.
  EXPECT_EQ(railsan("train" + kTeam + "--team " + team + " --out " + (dir_ / "r1").string(), "again"), 1);
  EXPECT_NE(err("again").find("--force"), std::string::npos) << err("again");
  EXPECT_EQ(nlohmann::json::parse(read_file(dir_ / "team" / "team.json"))["episodes"], 1);
  EXPECT_EQ(railsan("train --robots 3 --dqn-preset small --team " + team + " --out " + (dir_ / "r2").string(), "r2"), 1);
  EXPECT_NE(err("r2").find("team of 2 'small' robot(s)"), std::string::npos) << err("r2");

  std::string ckpt = read_file(dir_ / "team" / "agent-1.ckpt");
  ckpt[ckpt.size() / 2] = static_cast<char>(ckpt[ckpt.size() / 2] ^ 0x40);
  std::ofstream(dir_ / "team" / "agent-1.ckpt", std::ios::binary) << ckpt;
  EXPECT_EQ(railsan("train" + kTeam + "--team " + team + " --out " + (dir_ / "r3").string(), "r3"), 1);
  EXPECT_NE(err("r3").find("agent-1.ckpt is corrupt"), std::string::npos) << err("r3");
  EXPECT_EQ(railsan("eval" + kTeam + "--team " + team + " --out " + (dir_ / "e1").string(), "e1"), 1);
  EXPECT_NE(err("e1").find("agent-1.ckpt is corrupt"), std::string::npos) << err("e1");
  EXPECT_NE(std::system((bin("railsan") + " team " + team + " 2>" + (dir_ / "show.err").string() + " >/dev/null").c_str()), 0);
  EXPECT_NE(err("show").find("agent-1.ckpt is corrupt"), std::string::npos) << err("show");
}

TEST_F(Train, AnAgentStartedByHandOnACorruptCheckpointStopsWithTheReasonAndTheRunGoesOn) {
  ShmGuard shm;
  const std::string team = (dir_ / "team").string();
  ASSERT_EQ(railsan("train" + kTeam + "--episodes 1 --team " + team + " --out " + (dir_ / "r1").string(), "r1"), 0) << err("r1");
  std::string ckpt = read_file(dir_ / "team" / "agent-1.ckpt");
  std::ofstream(dir_ / "team" / "agent-1.ckpt", std::ios::binary) << ckpt.substr(0, ckpt.size() - 100);
  const std::string profile = "FASTRTPS_DEFAULT_PROFILES_FILE=" + std::string(RAILSAN_SOURCE_DATA_DIR) + "/deploy/fastdds/shm.xml";
  Process server({bin("railsan-server"), "--domain", std::to_string(domain_), "--map", default_map(), "--agents", "2",
                  "--episodes", "1", "--set", "episode.max_steps=60", "--out", (dir_ / "hand").string(), "--frame-every", "0"},
                 dir_ / "server.out", dir_ / "server.log", {profile});
  auto agent = [&](const std::string& id) {
    std::string log = "a";
    log += id;
    return std::make_unique<Process>(
        std::vector<std::string>{bin("railsan-agent"), "--id", id, "--domain", std::to_string(domain_), "--policy", "dqn",
                                 "--dqn-preset", "small", "--load", team},
        dir_ / (log + ".out"), dir_ / (log + ".log"), std::vector<std::string>{profile});
  };
  auto a0 = agent("0"), a1 = agent("1");
  ASSERT_TRUE(a1->wait_for(std::chrono::seconds(30)));
  EXPECT_EQ(a1->status(), 1);
  EXPECT_TRUE(contains(dir_ / "a1.log", "agent-1.ckpt is truncated")) << read_file(dir_ / "a1.log");
  // The server drops it when its participant goes and finishes the episode with agent 0.
  ASSERT_TRUE(server.wait_for(std::chrono::seconds(60))) << read_file(dir_ / "server.log");
  EXPECT_EQ(server.status(), 0) << read_file(dir_ / "server.log");
  EXPECT_TRUE(contains(dir_ / "server.log", "agent 1 lost"));
  ASSERT_TRUE(a0->wait_for(std::chrono::seconds(10)));
  EXPECT_EQ(a0->status(), 0);
}

TEST_F(Train, TeamExportKeepsTheWeightsAndDropsTheTrainingState) {
  ShmGuard shm;
  const std::string team = (dir_ / "team").string(), shipped = (dir_ / "shipped").string();
  ASSERT_EQ(railsan("train" + kTeam + "--episodes 1 --team " + team + " --out " + (dir_ / "r1").string(), "r1"), 0) << err("r1");
  ASSERT_EQ(std::system((bin("railsan") + " team " + team + " --export " + shipped + " > " + (dir_ / "show.out").string() +
                         " 2>&1").c_str()), 0) << read_file(dir_ / "show.out");
  EXPECT_TRUE(contains(dir_ / "show.out", "agent-1.ckpt: full"));
  const auto full = fs::file_size(dir_ / "team" / "agent-0.ckpt"), small = fs::file_size(dir_ / "shipped" / "agent-0.ckpt");
  EXPECT_LT(small * 3, full);
  // The exported team evaluates exactly like the full one: the same greedy episode.
  ASSERT_EQ(railsan("eval" + kTeam + "--episodes 1 --team " + team + " --out " + (dir_ / "ev").string(), "ev"), 0) << err("ev");
  ASSERT_EQ(railsan("eval" + kTeam + "--episodes 1 --team " + shipped + " --out " + (dir_ / "ev2").string(), "ev2"), 0)
      << err("ev2");
  EXPECT_EQ(read_file(dir_ / "ev2" / "steps.csv"), read_file(dir_ / "ev" / "steps.csv"));
}

// A team folder knows its preset (team.json): eval and run play it with that one unless
// --dqn-preset asks for another, which is refused naming both before anything starts.
TEST_F(Train, ATeamIsPlayedWithItsOwnPresetUnlessAnotherIsAsked) {
  ShmGuard shm;
  const std::string team = (dir_ / "team").string();
  ASSERT_EQ(railsan("train" + kTeam + "--episodes 1 --team " + team + " --out " + (dir_ / "t").string(), "t"), 0) << err("t");
  // No --dqn-preset (the default is fast): the team's 'small' is used, and said so.
  // (railsan() logs at warn; the choice is said at info.)
  const int status = std::system((bin("railsan") + " eval --robots 2 --episodes 1 --no-progress --set episode.max_steps=120 "
                                  "--domain " + std::to_string(domain_) + " --team " + team + " --out " +
                                  (dir_ / "e1").string() + " 2>" + (dir_ / "e1.err").string()).c_str());
  ASSERT_EQ(status, 0) << err("e1");
  EXPECT_NE(err("e1").find("its robots are 'small' learners"), std::string::npos) << err("e1");
  EXPECT_TRUE(fs::exists(dir_ / "e1" / "episodes.csv"));
  ASSERT_EQ(railsan("run --robots 2 --policy dqn --episodes 1 --runtime in-process --team " + team + " --out " +
                        (dir_ / "r1").string(),
                    "r1"),
            0)
      << err("r1");
  EXPECT_EQ(split_csv(split_lines(read_file(dir_ / "r1" / "episodes.csv"))[1])[3], "dqn");
  // Asked for explicitly, another preset is refused, naming the file and both presets.
  EXPECT_EQ(railsan("eval --robots 2 --dqn-preset fast --episodes 1 --team " + team + " --out " + (dir_ / "e2").string(), "e2"),
            1);
  EXPECT_NE(err("e2").find("agent-0.ckpt holds a 'small' learner; --dqn-preset is fast"), std::string::npos) << err("e2");
  EXPECT_FALSE(fs::exists(dir_ / "e2" / "logs"));
}

TEST_F(Train, RunStartsFromATeamInBothRuntimesAlikeAndNeverWritesToIt) {
  ShmGuard shm;
  const std::string team = (dir_ / "team").string();
  ASSERT_EQ(railsan("train" + kTeam + "--episodes 1 --team " + team + " --out " + (dir_ / "r1").string(), "r1"), 0) << err("r1");
  const std::string before = read_file(dir_ / "team" / "agent-1.ckpt");
  const std::string args = "run" + kTeam + "--policy dqn --episodes 1 --frame-every 0 --team " + team;
  ASSERT_EQ(railsan(args + " --runtime dds --out " + (dir_ / "dds").string(), "dds"), 0) << err("dds");
  ASSERT_EQ(railsan(args + " --runtime in-process --out " + (dir_ / "local").string(), "local"), 0) << err("local");
  const std::string dds = read_file(dir_ / "dds" / "steps.csv");
  EXPECT_EQ(split_lines(dds).size(), 1u + 2u * 120u);
  EXPECT_EQ(dds, read_file(dir_ / "local" / "steps.csv"));
  EXPECT_EQ(read_file(dir_ / "team" / "agent-1.ckpt"), before);  // the team it started from is untouched...
  for (const char* run : {"dds", "local"}) {                        // ...what it learnt is in the run folder
    EXPECT_TRUE(fs::exists(dir_ / run / "team" / "agent-1.ckpt")) << run;
  }
  // It went on learning from the team's state, not from scratch: a run from a fresh learner differs.
  ASSERT_EQ(railsan("run" + kTeam + "--policy dqn --episodes 1 --frame-every 0 --runtime in-process --out " +
                    (dir_ / "fresh").string(), "fresh"), 0);
  EXPECT_NE(read_file(dir_ / "fresh" / "steps.csv"), dds);
}

TEST_F(Train, AutoPolicyPlaysTheShippedTeam) {
  // teams/termini-fast-8r ships with the repository (made by `railsan train`, docs/learning.md).
  const fs::path shipped = fs::path(RAILSAN_SOURCE_DATA_DIR) / "teams" / "termini-fast-8r";
  ASSERT_TRUE(fs::exists(shipped / "team.json"));
  const std::string before = read_file(shipped / "agent-3.ckpt");
  const int status = std::system((bin("railsan") + " run --robots 8 --episodes 1 --seed 1000003 --frame-every 0 --runtime "
                                  "in-process --no-progress --out " + (dir_ / "auto").string() + " 2>" +
                                  (dir_ / "auto.err").string()).c_str());
  ASSERT_EQ(status, 0) << err("auto");
  EXPECT_NE(err("auto").find("policy dqn (trained team"), std::string::npos) << err("auto");
  const auto row = split_csv(split_lines(read_file(dir_ / "auto" / "episodes.csv"))[1]);
  EXPECT_EQ(row[3], "dqn");
  EXPECT_EQ(row[5], "1") << "the trained team of 8 cleans 98% within 400 steps";
  EXPECT_TRUE(fs::exists(dir_ / "auto" / "team" / "agent-7.ckpt"));
  EXPECT_EQ(read_file(shipped / "agent-3.ckpt"), before);
  // Fresh learners on the same episode do not get there: the team's training is what counts.
  ASSERT_EQ(std::system((bin("railsan") + " run --robots 8 --policy dqn --episodes 1 --seed 1000003 --frame-every 0 "
                         "--runtime in-process --no-progress --log-level warn --out " + (dir_ / "fresh").string()).c_str()), 0);
  const auto fresh = split_csv(split_lines(read_file(dir_ / "fresh" / "episodes.csv"))[1]);
  EXPECT_GT(std::stoi(fresh[4]), std::stoi(row[4]));
}

TEST_F(Train, AutoPolicyFallsBackToGreedyWithoutATrainedTeam) {
  ShmGuard shm;
  ASSERT_EQ(railsan("run --robots 3 --episodes 1 --frame-every 0 --runtime in-process --out " + (dir_ / "a").string(), "a"), 0);
  EXPECT_EQ(split_csv(split_lines(read_file(dir_ / "a" / "episodes.csv"))[1])[3], "greedy");
  EXPECT_EQ(railsan("run --robots 3 --policy greedy --team " + (dir_ / "t").string() + " --out " + (dir_ / "b").string(), "b"), 1);
  EXPECT_NE(err("b").find("--team is for --policy dqn"), std::string::npos) << err("b");
}

TEST_F(Train, AHeterogeneousTeamRunsAlikeInBothRuntimesAndTrainsAndEvaluatesWithItsBodies) {
  ShmGuard shm;
  const std::string bodies = " --robots 3 --footprints 1,2,0 --speeds 1,1,3 --episodes 2 --frame-every 0 --seed 8 ";
  ASSERT_EQ(railsan("run --policy planner" + bodies + "--out " + (dir_ / "dds").string(), "dds"), 0) << err("dds");
  ASSERT_EQ(railsan("run --runtime in-process --policy planner" + bodies + "--out " + (dir_ / "inproc").string(), "inproc"), 0)
      << err("inproc");
  const std::string steps = read_file(dir_ / "dds" / "steps.csv");
  EXPECT_EQ(steps, read_file(dir_ / "inproc" / "steps.csv"));
  EXPECT_EQ(longest_move(steps, "0"), 1);
  EXPECT_EQ(longest_move(steps, "2"), 3);  // the fast one

  // Learners with their own bodies: team.json keeps them, eval plays them, other bodies are refused.
  const std::string team = (dir_ / "hteam").string();
  ASSERT_EQ(railsan("train --robots 2 --dqn-preset small --seed 5 --episodes 2 --footprints 2,1 --speeds 1,2 --team " + team +
                        " --out " + (dir_ / "t1").string(),
                    "t1"),
            0)
      << err("t1");
  const auto t = nlohmann::json::parse(read_file(dir_ / "hteam" / "team.json"));
  EXPECT_EQ(t["footprints"], nlohmann::json::array({2, 1}));
  EXPECT_EQ(t["speeds"], nlohmann::json::array({1, 2}));
  ASSERT_EQ(railsan("eval --robots 2 --dqn-preset small --episodes 1 --team " + team + " --out " + (dir_ / "e1").string(), "e1"), 0)
      << err("e1");
  EXPECT_EQ(longest_move(read_file(dir_ / "e1" / "steps.csv"), "1"), 2);
  EXPECT_EQ(railsan("eval --robots 2 --dqn-preset small --episodes 1 --speeds 1 --team " + team + " --out " +
                        (dir_ / "e2").string(),
                    "e2"),
            1);
  EXPECT_NE(err("e2").find("was trained with robots of r2/s1, r1/s2"), std::string::npos) << err("e2");
  EXPECT_FALSE(fs::exists(dir_ / "e2" / "episodes.csv"));
  // Resuming the training with other bodies is refused too; with none given it keeps the team's.
  EXPECT_EQ(railsan("train --robots 2 --dqn-preset small --episodes 1 --footprints 1 --team " + team + " --out " +
                        (dir_ / "t2").string(),
                    "t2"),
            1);
  ASSERT_EQ(railsan("train --robots 2 --dqn-preset small --episodes 1 --team " + team + " --out " + (dir_ / "t3").string(), "t3"),
            0)
      << err("t3");
  EXPECT_EQ(longest_move(read_file(dir_ / "t3" / "steps.csv"), "1"), 2);
}

}  // namespace
}  // namespace railsan::test
