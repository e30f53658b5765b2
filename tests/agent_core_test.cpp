// AgentCore without DDS: the lifecycle, and what the robot sends for every order of arrival of
// the server's samples (frames, results and controls travel on separate topics and are repaired
// independently, so any interleaving can happen), with duplicates, late and lost samples, a dead
// server and a rejoin. Expected outputs are written out by hand from the protocol (docs/dds.md).
#include <algorithm>
#include <chrono>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "agent_core.h"
#include "protocol/codec.h"
#include "sim/seeds.h"

namespace railsan::agent {
namespace {

using protocol::AgentAction;
using protocol::AgentHello;
using protocol::AgentResult;
using protocol::AgentTelemetry;
using protocol::EpisodeControl;
using protocol::EpisodeEvent;
using protocol::HeatmapFrame;
using protocol::StationMapSample;
using std::chrono::milliseconds;
using std::chrono::seconds;

constexpr std::uint32_t kMe = 7;
constexpr std::uint32_t kRun = 0xabc;
constexpr std::uint64_t kSeed = 1234;
const std::string kServer = "server-key";

// Answers step s with action s % 8 and records what it was shown.
struct ScriptedPolicy : policy::Policy {
  struct Log {
    std::vector<std::uint64_t> resets;
    std::vector<int> acted_steps;
    std::vector<sim::Cell> acted_from;
    std::vector<std::size_t> team_sizes;
    std::vector<double> rewards;
    std::vector<bool> dones;
  };
  explicit ScriptedPolicy(std::shared_ptr<Log> shared) : log(std::move(shared)) {}
  void reset(std::uint64_t seed) override { log->resets.push_back(seed); }
  sim::Action act(const policy::Observation& o) override {
    log->acted_steps.push_back(o.step);
    log->acted_from.push_back(o.self);
    log->team_sizes.push_back(o.team.size());
    return static_cast<sim::Action>(o.step % sim::kActionCount);
  }
  void feedback(double reward, bool done) override {
    log->rewards.push_back(reward);
    log->dones.push_back(done);
  }
  std::string_view name() const override { return "scripted"; }
  std::shared_ptr<Log> log;
};

std::shared_ptr<const sim::StationMap> open_map(int rows, int cols) {
  auto map = std::make_shared<sim::StationMap>();
  map->free = cv::Mat1b(rows, cols, std::uint8_t{1});
  map->name = "test";
  return map;
}

const auto t0 = Clock::time_point{} + seconds(100);

struct AgentCoreTest : ::testing::Test {
  std::shared_ptr<ScriptedPolicy::Log> log = std::make_shared<ScriptedPolicy::Log>();
  std::vector<PolicyRequest> requests;
  bool fixed_footprint = false;
  AgentIdentity identity{kMe, "scripted", 0x1122334455667788ULL, -1, 2, false, 2};
  std::unique_ptr<AgentCore> core;
  std::shared_ptr<const sim::StationMap> map = open_map(4, 5);

  void make_core() {
    core = std::make_unique<AgentCore>(identity, [this](const PolicyRequest& r) {
      requests.push_back(r);
      return RobotPolicy{std::make_unique<ScriptedPolicy>(log), fixed_footprint};
    }, t0);
  }
  void SetUp() override { make_core(); }

  StationMapSample announcement(std::uint32_t run = kRun) const { return {protocol::kProtocolVersion, run, 0xfeed, map}; }
  static EpisodeControl start(std::uint32_t episode, int footprint = 1, std::uint32_t run = kRun) {
    EpisodeControl c = control(EpisodeEvent::kStart, episode, run);
    c.seed = kSeed + episode;
    // Two robots: agent 3 (index 0) and this one (index 1), which starts at (2, 3).
    c.team = {{3, 0, {0, 0}, {1, 1}}, {kMe, 1, {2, 3}, {footprint, 2}}};
    return c;
  }
  static EpisodeControl control(EpisodeEvent e, std::uint32_t episode, std::uint32_t run = kRun) {
    EpisodeControl c;
    c.run_id = run;
    c.event = e;
    c.event_value = static_cast<int>(e);
    c.episode = episode;
    return c;
  }
  static HeatmapFrame frame(std::uint32_t episode, std::uint32_t step, bool done = false, std::uint32_t run = kRun) {
    HeatmapFrame f;
    f.run_id = run;
    f.episode = episode;
    f.step = step;
    f.rows = 4;
    f.cols = 5;
    f.priority_q.assign(20, 1000);
    f.done = done;
    f.robots = {{0, 0}, {2, 3}};
    return f;
  }
  static AgentResult result(std::uint32_t episode, std::uint32_t step, double reward = 0.5, bool done = false,
                            bool acted = true) {
    AgentResult r;
    r.agent_id = kMe;
    r.run_id = kRun;
    r.episode = episode;
    r.step = step;
    r.position = {2, static_cast<int>(3 + step)};
    r.acted = acted;
    r.reward = reward;
    r.done = done;
    return r;
  }
  void join() {
    ASSERT_EQ(core->on_map(kServer, announcement()).size(), 1u);
    ASSERT_EQ(core->state(), AgentState::Ready);
  }
};

std::vector<AgentAction> actions_in(const Outputs& out) {
  std::vector<AgentAction> a;
  for (const Output& o : out) {
    if (const auto* x = std::get_if<AgentAction>(&o)) a.push_back(*x);
  }
  return a;
}

void expect_action(const Outputs& out, std::uint32_t episode, std::uint32_t step) {
  const std::vector<AgentAction> a = actions_in(out);
  ASSERT_EQ(a.size(), 1u) << "episode " << episode << " step " << step;
  EXPECT_EQ(a[0].agent_id, kMe);
  EXPECT_EQ(a[0].run_id, kRun);
  EXPECT_EQ(a[0].episode, episode);
  EXPECT_EQ(a[0].step, step);
  EXPECT_EQ(a[0].action, static_cast<int>(step % 8));
}

TEST_F(AgentCoreTest, TheLifecycleGoesFromTheMapThroughAnEpisodeToTheRunsEnd) {
  EXPECT_EQ(core->state(), AgentState::WaitingForMap);
  EXPECT_EQ(core->status_line(), "waiting for the server");
  EXPECT_EQ(core->exit_status(), -1);

  Outputs out = core->on_map(kServer, announcement());
  ASSERT_EQ(out.size(), 1u);
  const AgentHello& h = std::get<AgentHello>(out[0]);
  EXPECT_EQ(h.agent_id, kMe);
  EXPECT_EQ(h.protocol, protocol::kProtocolVersion);
  EXPECT_EQ(h.incarnation, 0x1122334455667788ULL);
  EXPECT_EQ(h.policy, "scripted");
  EXPECT_EQ(h.run_id, kRun);
  EXPECT_EQ(h.map_rows, 4u);
  EXPECT_EQ(h.map_cols, 5u);
  EXPECT_EQ(h.map_hash, 0xfeedu);
  EXPECT_EQ(h.footprint_radius_cells, -1);
  EXPECT_EQ(h.speed_cells, 2);
  EXPECT_EQ(core->state(), AgentState::Ready);
  EXPECT_EQ(core->status_line(), "run 00000abc between episodes");

  EXPECT_TRUE(core->on_control(start(1)).empty());
  EXPECT_EQ(core->state(), AgentState::Playing);
  EXPECT_EQ(core->status_line(), "run 00000abc episode 1");
  ASSERT_EQ(requests.size(), 1u);
  EXPECT_EQ(requests[0].footprint_radius_cells, 1);
  EXPECT_EQ(requests[0].first_episode_seed, kSeed + 1);
  EXPECT_EQ(requests[0].map, map);
  // The seed the in-process runner gives robot 1 too (sim/seeds.h): both runtimes must agree.
  EXPECT_EQ(log->resets, std::vector<std::uint64_t>{sim::agent_seed(kSeed + 1, 1)});

  expect_action(core->on_frame(frame(1, 0)), 1, 0);
  EXPECT_EQ(log->acted_from.back(), (sim::Cell{2, 3}));
  EXPECT_EQ(log->team_sizes.back(), 2u);
  EXPECT_TRUE(core->on_result(result(1, 1, 0.25)).empty());  // its frame is not here yet
  expect_action(core->on_frame(frame(1, 1)), 1, 1);
  EXPECT_EQ(log->acted_from.back(), (sim::Cell{2, 4}));  // from the result's position

  out = core->on_result(result(1, 2, 1.0, true));
  ASSERT_EQ(out.size(), 1u);
  const AgentTelemetry& d = std::get<AgentTelemetry>(out[0]);
  EXPECT_EQ(d.agent_id, kMe);
  EXPECT_EQ(d.run_id, kRun);
  EXPECT_EQ(d.episode, 1u);
  EXPECT_EQ(d.step, 2u);  // the episode's last
  EXPECT_DOUBLE_EQ(d.episode_return, 1.25);
  EXPECT_EQ(log->rewards, (std::vector<double>{0.25, 1.0}));
  EXPECT_EQ(log->dones, (std::vector<bool>{false, true}));
  EXPECT_EQ(core->state(), AgentState::Ready);
  EXPECT_EQ(core->episodes_played(), 1u);

  out = core->on_control(control(EpisodeEvent::kRunEnd, 1));
  ASSERT_EQ(out.size(), 1u);
  EXPECT_TRUE(std::get<SaveCheckpoint>(out[0]).final);
  EXPECT_EQ(std::get<SaveCheckpoint>(out[0]).episodes_played, 1u);
  EXPECT_EQ(core->state(), AgentState::Finished);
  EXPECT_EQ(core->exit_status(), 0);
  EXPECT_TRUE(core->on_control(start(2)).empty());  // over: nothing more
  EXPECT_TRUE(core->stop().empty());
}

// Steps 1..3 of an episode, each with its result and frame in either order, and the episode start
// and the first frame in either order (the frame may overtake its start): 2^4 interleavings, each
// answering every step exactly once.
TEST_F(AgentCoreTest, EveryOrderOfFrameResultAndStartAnswersEachStepOnce) {
  for (unsigned order = 0; order < 16; ++order) {
    SCOPED_TRACE(order);
    make_core();
    join();
    std::vector<AgentAction> sent;
    auto add = [&](const Outputs& out) {
      for (const AgentAction& a : actions_in(out)) sent.push_back(a);
    };
    if (order & 1) {
      add(core->on_frame(frame(1, 0)));  // before its start: kept
      EXPECT_TRUE(sent.empty());
      add(core->on_control(start(1)));
    } else {
      add(core->on_control(start(1)));
      add(core->on_frame(frame(1, 0)));
    }
    for (std::uint32_t step = 1; step <= 3; ++step) {
      if (order & (1u << step)) {
        add(core->on_frame(frame(1, step)));
        add(core->on_result(result(1, step)));
      } else {
        add(core->on_result(result(1, step)));
        add(core->on_frame(frame(1, step)));
      }
    }
    ASSERT_EQ(sent.size(), 4u);
    for (std::uint32_t step = 0; step < 4; ++step) {
      EXPECT_EQ(sent[step].step, step);
      EXPECT_EQ(sent[step].action, static_cast<int>(step));
    }
  }
}

// The end of an episode arrives as the last result (done), the final frame (done) and an
// EPISODE_END control. When the result comes first, the robot reports the episode, whatever the
// order of the other two; any of them alone ends its play.
TEST_F(AgentCoreTest, TheEpisodesEndInAnyOrderLeavesTheRobotReady) {
  for (int order = 0; order < 6; ++order) {
    SCOPED_TRACE(order);
    make_core();
    join();
    core->on_control(start(1));
    core->on_frame(frame(1, 0));
    std::vector<int> seq = {0, 1, 2};
    for (int i = 0; i < order; ++i) std::next_permutation(seq.begin(), seq.end());
    int reports = 0;
    for (int which : seq) {
      Outputs out = which == 0   ? core->on_result(result(1, 1, 0.5, true))
                    : which == 1 ? core->on_frame(frame(1, 1, true))
                                 : core->on_control(control(EpisodeEvent::kEnd, 1));
      reports += static_cast<int>(std::count_if(out.begin(), out.end(), [](const Output& o) {
        return std::holds_alternative<AgentTelemetry>(o);
      }));
      EXPECT_TRUE(actions_in(out).empty());
      EXPECT_EQ(core->state(), AgentState::Ready);
    }
    EXPECT_EQ(reports, seq[0] == 0 ? 1 : 0);
  }
}

TEST_F(AgentCoreTest, DuplicatesAreAnsweredOnce) {
  join();
  EXPECT_EQ(core->on_map(kServer, announcement()).size(), 1u);  // a repeated map: a repeated hello
  core->on_control(start(1));
  core->on_control(start(1));  // transient-local catch-up
  EXPECT_EQ(log->resets.size(), 1u);
  expect_action(core->on_frame(frame(1, 0)), 1, 0);
  EXPECT_TRUE(core->on_frame(frame(1, 0)).empty());
  EXPECT_TRUE(core->on_result(result(1, 1, 0.5)).empty());
  expect_action(core->on_frame(frame(1, 1)), 1, 1);
  EXPECT_TRUE(core->on_result(result(1, 1, 0.5)).empty());
  EXPECT_TRUE(core->on_frame(frame(1, 1)).empty());
  EXPECT_EQ(log->rewards, std::vector<double>{0.5});
  const Outputs out = core->on_result(result(1, 2, 0.5, true));
  ASSERT_EQ(out.size(), 1u);
  EXPECT_DOUBLE_EQ(std::get<AgentTelemetry>(out[0]).episode_return, 1.0);
  EXPECT_TRUE(core->on_result(result(1, 2, 0.5, true)).empty());
  EXPECT_EQ(core->episodes_played(), 1u);
}

TEST_F(AgentCoreTest, LateSamplesOfAnotherEpisodeOrRunAreIgnored) {
  join();
  core->on_control(start(2));
  EXPECT_TRUE(core->on_frame(frame(1, 0)).empty());                          // an older episode
  EXPECT_TRUE(core->on_frame(frame(2, 0, false, kRun + 1)).empty());          // another run
  EXPECT_TRUE(core->on_control(start(3, 1, kRun + 1)).empty());               // another run's start
  EXPECT_TRUE(core->on_control(control(EpisodeEvent::kRunEnd, 2, kRun + 1)).empty());
  EXPECT_EQ(core->state(), AgentState::Playing);
  EXPECT_EQ(core->episode(), 2u);
  expect_action(core->on_frame(frame(2, 0)), 2, 0);
  core->on_result(result(2, 2));
  EXPECT_TRUE(core->on_result(result(2, 1)).empty());  // overtaken by step 2
  EXPECT_TRUE(core->on_frame(frame(2, 1)).empty());     // step 1's frame, late
  expect_action(core->on_frame(frame(2, 2)), 2, 2);
  EXPECT_EQ(log->acted_steps, (std::vector<int>{0, 2}));
  EXPECT_TRUE(core->on_control(control(EpisodeEvent::kEnd, 1)).empty());  // not this episode
  EXPECT_EQ(core->state(), AgentState::Playing);
}

// A lost result: the robot does not know where it is, so it waits; the server's next result (the
// robot idled, acted = false) lets it act again, and an idle step is no transition for the learner.
TEST_F(AgentCoreTest, ALostResultWaitsForTheNextOne) {
  join();
  core->on_control(start(1));
  expect_action(core->on_frame(frame(1, 0)), 1, 0);
  EXPECT_TRUE(core->on_frame(frame(1, 1)).empty());  // result 1 lost
  core->on_result(result(1, 2, -0.1, false, false));
  expect_action(core->on_frame(frame(1, 2)), 1, 2);
  EXPECT_TRUE(log->rewards.empty());
}

TEST_F(AgentCoreTest, AFrameAheadOfItsStartIsAnsweredAtTheStart) {
  join();
  EXPECT_TRUE(core->on_frame(frame(2, 0)).empty());
  EXPECT_TRUE(core->on_frame(frame(1, 0, false, kRun + 1)).empty());  // another run's: not kept
  expect_action(core->on_control(start(2)), 2, 0);
}

TEST_F(AgentCoreTest, FramesThatDoNotFitTheMapOrTeamAreCountedAndIgnored) {
  join();
  core->on_control(start(1));
  HeatmapFrame small = frame(1, 0);
  small.priority_q.pop_back();
  EXPECT_TRUE(core->on_frame(std::move(small)).empty());
  HeatmapFrame outside = frame(1, 0);
  outside.robots[0] = {4, 0};
  EXPECT_TRUE(core->on_frame(std::move(outside)).empty());
  HeatmapFrame three = frame(1, 0);
  three.robots.push_back({1, 1});
  EXPECT_TRUE(core->on_frame(std::move(three)).empty());
  EXPECT_EQ(core->broken_frames(), 3u);
  expect_action(core->on_frame(frame(1, 0)), 1, 0);
}

TEST_F(AgentCoreTest, StartsThatDoNotNameThisRobotOrGiveABadBodyAreIgnored) {
  join();
  EpisodeControl others = start(1);
  others.team.pop_back();
  EXPECT_TRUE(core->on_control(others).empty());
  EXPECT_TRUE(core->on_control(start(1, 11)).empty());  // footprint 11 > 10
  EXPECT_TRUE(core->on_control(control(EpisodeEvent::kUnknown, 1)).empty());
  EXPECT_EQ(core->state(), AgentState::Ready);
  EXPECT_TRUE(requests.empty());
}

TEST_F(AgentCoreTest, ALearnerRefusesANewFootprintAndFails) {
  fixed_footprint = true;
  make_core();
  join();
  core->on_control(start(1, 1));
  core->on_control(start(2, 1));
  EXPECT_EQ(core->state(), AgentState::Playing);
  core->on_control(start(3, 2));
  EXPECT_EQ(core->state(), AgentState::Failed);
  EXPECT_EQ(core->failure(), "the server gave this robot a footprint radius of 2 after 1");
  EXPECT_EQ(core->exit_status(), 1);
  EXPECT_TRUE(core->on_frame(frame(3, 0)).empty());
  EXPECT_EQ(requests.size(), 1u);
}

TEST_F(AgentCoreTest, ABaselineTakesANewFootprint) {
  join();
  core->on_control(start(1, 1));
  core->on_control(start(2, 2));
  EXPECT_EQ(core->state(), AgentState::Playing);
  EXPECT_EQ(requests.size(), 1u);  // one policy for the run
  EXPECT_EQ(log->resets.size(), 2u);
}

TEST_F(AgentCoreTest, APolicyThatCannotBeMadeFailsTheRobot) {
  core = std::make_unique<AgentCore>(identity, [](const PolicyRequest&) -> RobotPolicy {
    throw std::runtime_error("evaluation needs a checkpoint");
  }, t0);
  join();
  core->on_control(start(1));
  EXPECT_EQ(core->state(), AgentState::Failed);
  EXPECT_EQ(core->failure(), "evaluation needs a checkpoint");
}

TEST_F(AgentCoreTest, CheckpointsAreRequestedEveryFewEpisodesAndAtTheEnd) {
  join();  // identity: every 2 episodes
  std::vector<SaveCheckpoint> saves;
  for (std::uint32_t e = 1; e <= 5; ++e) {
    core->on_control(start(e));
    core->on_frame(frame(e, 0));
    for (const Output& o : core->on_result(result(e, 1, 0.5, true))) {
      if (const auto* s = std::get_if<SaveCheckpoint>(&o)) saves.push_back(*s);
    }
  }
  ASSERT_EQ(saves.size(), 2u);
  EXPECT_FALSE(saves[0].final);
  EXPECT_EQ(saves[0].episodes_played, 2u);
  EXPECT_EQ(saves[1].episodes_played, 4u);
  const Outputs out = core->stop();
  ASSERT_EQ(out.size(), 1u);
  EXPECT_TRUE(std::get<SaveCheckpoint>(out[0]).final);
  EXPECT_EQ(std::get<SaveCheckpoint>(out[0]).episodes_played, 5u);
  EXPECT_EQ(core->state(), AgentState::Stopped);
  EXPECT_EQ(core->exit_status(), 130);
}

TEST_F(AgentCoreTest, ADeadServerMakesTheRobotRejoinAfterThreeSeconds) {
  join();
  core->on_control(start(1));
  core->on_participant_lost("someone-else", t0);
  EXPECT_FALSE(core->server_lost());
  core->on_participant_lost(kServer, t0 + seconds(1));
  EXPECT_TRUE(core->server_lost());
  EXPECT_EQ(core->state(), AgentState::Playing);  // until the lease runs out, it keeps its state
  EXPECT_TRUE(core->tick(t0 + seconds(4)).empty());  // exactly 3 s: not yet
  const Outputs out = core->tick(t0 + seconds(4) + milliseconds(1));
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(std::get<Rejoin>(out[0]).why, "no server for 3 s");
  EXPECT_EQ(core->state(), AgentState::Rejoining);
  EXPECT_EQ(core->map(), nullptr);
  EXPECT_TRUE(core->on_map(kServer, announcement()).empty());  // the old participant's: ignored
  EXPECT_TRUE(core->tick(t0 + seconds(60)).empty());
  core->rejoined(t0 + seconds(5));
  EXPECT_EQ(core->state(), AgentState::WaitingForMap);
  EXPECT_FALSE(core->server_lost());
}

TEST_F(AgentCoreTest, AMapFromAServerThatCameBackCancelsTheRejoin) {
  join();
  core->on_participant_lost(kServer, t0);
  core->on_map("new-server", announcement());
  EXPECT_FALSE(core->server_lost());
  EXPECT_TRUE(core->tick(t0 + seconds(10)).empty());
  core->on_participant_lost(kServer, t0 + seconds(10));  // the old one: no longer the server
  EXPECT_FALSE(core->server_lost());
}

// A restarted server has a new run id: the robot greets it, leaves the old run's episode, and keeps
// its policy (a learner keeps what it learnt).
TEST_F(AgentCoreTest, AfterAServerRestartTheRobotGreetsTheNewRunAndPlaysOn) {
  join();
  core->on_control(start(4));
  expect_action(core->on_frame(frame(4, 0)), 4, 0);
  core->on_participant_lost(kServer, t0);
  ASSERT_EQ(core->tick(t0 + seconds(5)).size(), 1u);
  core->rejoined(t0 + seconds(5));
  const Outputs out = core->on_map("restarted", announcement(kRun + 1));
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(std::get<AgentHello>(out[0]).run_id, kRun + 1);
  EXPECT_EQ(core->state(), AgentState::Ready);
  EXPECT_TRUE(core->on_result(result(4, 1)).empty());  // the old run's
  EpisodeControl s = start(1, 1, kRun + 1);
  core->on_control(s);
  EXPECT_EQ(core->state(), AgentState::Playing);
  const std::vector<AgentAction> a = actions_in(core->on_frame(frame(1, 0, false, kRun + 1)));
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].run_id, kRun + 1);
  EXPECT_EQ(requests.size(), 1u);
}

TEST_F(AgentCoreTest, ASecuredRobotWithoutAMapRejoinsAfterEightSeconds) {
  EXPECT_TRUE(core->tick(t0 + seconds(30)).empty());  // not secured: it waits
  identity.secured = true;
  make_core();
  EXPECT_TRUE(core->tick(t0 + seconds(8)).empty());
  const Outputs out = core->tick(t0 + seconds(8) + milliseconds(1));
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(std::get<Rejoin>(out[0]).why, "no station map 8 s after joining the secured domain");
  core->rejoined(t0 + seconds(9));
  EXPECT_TRUE(core->tick(t0 + seconds(17)).empty());  // counted from the new join
  join();
  EXPECT_TRUE(core->tick(t0 + seconds(60)).empty());  // holds a map
}

TEST_F(AgentCoreTest, AMapRefusedAtTheBoundaryStillNamesTheServer) {
  EXPECT_TRUE(core->on_map(kServer, std::nullopt).empty());
  EXPECT_EQ(core->state(), AgentState::WaitingForMap);
  core->on_participant_lost(kServer, t0);
  EXPECT_TRUE(core->server_lost());
}

TEST_F(AgentCoreTest, AFailedOutputEndsTheRobot) {
  join();
  core->fail("cannot write /x/agent-7.ckpt");
  EXPECT_EQ(core->state(), AgentState::Failed);
  EXPECT_EQ(core->exit_status(), 1);
  EXPECT_TRUE(core->stop().empty());
  EXPECT_EQ(core->failure(), "cannot write /x/agent-7.ckpt");
}

}  // namespace
}  // namespace railsan::agent
