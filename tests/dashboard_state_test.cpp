// The dashboard's view of a run without DDS (tools/dashboard/live_state.h): samples go in as the
// wire would hand them over, and the state, metrics and PNG come out; expectations by hand.
#include <cmath>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "live_state.h"
#include "protocol/codec.h"
#include "sim_test_support.h"

namespace railsan::dashboard {
namespace {

// A 3 x 4 open map of run 7, a team of agents 5 (robot 0) and 9 (robot 1), and episode 1 started.
class View : public ::testing::Test {
 protected:
  void SetUp() override {
    map_.run_id = 7;
    map_.map = test::open_map(3, 4);
    state_.on_map(map_);
    protocol::EpisodeControl start;
    start.run_id = 7;
    start.event = protocol::EpisodeEvent::kStart;
    start.episode = 1;
    start.max_steps = 10;
    start.team = {{5, 0, {0, 0}, {1, 1}}, {9, 1, {2, 3}, {1, 1}}};
    state_.on_control(start);
  }
  protocol::HeatmapFrame frame(std::uint32_t step, double clean) const {
    protocol::HeatmapFrame f;
    f.run_id = 7;
    f.episode = 1;
    f.step = step;
    f.rows = 3;
    f.cols = 4;
    f.priority_q.assign(12, 65535);
    f.clean_fraction = clean;
    f.robots = {{0, 1}, {2, 2}};
    return f;
  }
  protocol::AgentResult result(std::uint32_t agent, std::uint32_t step, double reward, double episode_return = 0) const {
    protocol::AgentResult r;
    r.agent_id = agent;
    r.run_id = 7;
    r.episode = 1;
    r.step = step;
    r.reward = reward;
    r.episode_return = episode_return;
    r.cleaned = cv::Rect(0, 0, 2, 2);
    return r;
  }
  protocol::StationMapSample map_;
  LiveState state_{0.05};
};

TEST_F(View, ARobotsRewardIsItsNewestStepsAndItsReturnTheServersSumEvenOverAMissedResult) {
  state_.on_result(result(5, 1, 0.25, 0.25));
  state_.on_result(result(5, 2, 0.5, 0.75));
  state_.on_result(result(5, 2, 0.5, 0.75));  // a repeat
  auto s = state_.state_json(false, false);
  EXPECT_EQ(s["robots"][0]["agent_id"], 5);
  EXPECT_EQ(s["robots"][0]["result_step"], 2);
  EXPECT_DOUBLE_EQ(s["robots"][0]["reward"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(s["robots"][0]["episode_return"].get<double>(), 0.75);
  EXPECT_EQ(s["robots"][1]["result_step"], 0);  // agent 9 has no result yet
  // Step 3's result never came (a lagging reader keeps only the newest): step 4's return has it.
  state_.on_result(result(5, 4, -2.0, 0.75 + 1.5 - 2.0));
  s = state_.state_json(false, false);
  EXPECT_EQ(s["robots"][0]["result_step"], 4);
  EXPECT_DOUBLE_EQ(s["robots"][0]["reward"].get<double>(), -2.0);
  EXPECT_DOUBLE_EQ(s["robots"][0]["episode_return"].get<double>(), 0.25);
}

TEST_F(View, AResultWithANonFiniteRewardOrReturnIsRefusedAndChangesNothing) {
  state_.on_result(result(5, 1, 0.25, 0.25));
  state_.on_result(result(5, 2, std::nan(""), 0.25));
  state_.on_result(result(5, 3, 1.0, std::numeric_limits<double>::infinity()));
  state_.on_result(result(5, 4, -std::numeric_limits<double>::infinity(), 1.0));
  const auto s = state_.state_json(false, false);
  EXPECT_EQ(s["robots"][0]["result_step"], 1);
  EXPECT_DOUBLE_EQ(s["robots"][0]["reward"].get<double>(), 0.25);
  EXPECT_DOUBLE_EQ(s["robots"][0]["episode_return"].get<double>(), 0.25);
  EXPECT_EQ(state_.refused().at("agent_result"), 3u);
}

TEST_F(View, SamplesOfAnotherRunOrOlderThanTheFrameShownAreNotShown) {
  state_.on_frame(frame(3, 0.5));
  auto other = frame(4, 0.9);
  other.run_id = 8;
  state_.on_frame(other);
  state_.on_frame(frame(2, 0.1));  // older than step 3
  auto r = result(5, 1, 1.0);
  r.run_id = 8;
  state_.on_result(r);
  const auto s = state_.state_json(false, false);
  EXPECT_EQ(s["frame"]["step"], 3);
  EXPECT_DOUBLE_EQ(s["frame"]["clean_fraction"].get<double>(), 0.5);
  EXPECT_EQ(s["robots"][0]["result_step"], 0);
  EXPECT_EQ(state_.refused().at("heatmap"), 1u);
  EXPECT_EQ(state_.refused().at("agent_result"), 1u);
  // A frame whose size is not the map's is refused too.
  auto wrong = frame(5, 0.2);
  wrong.priority_q.pop_back();
  state_.on_frame(wrong);
  EXPECT_EQ(state_.refused().at("heatmap"), 2u);
}

TEST_F(View, MetricsBeforeAnyFrameSayNaNAndAfterOneItsValues) {
  EXPECT_NE(state_.metrics_text().find("\nrailsan_clean_fraction NaN\n"), std::string::npos);
  state_.on_frame(frame(3, 0.5));
  state_.on_result(result(9, 3, 0.125));
  const std::string m = state_.metrics_text();
  EXPECT_NE(m.find("\nrailsan_step 3\n"), std::string::npos) << m;
  EXPECT_NE(m.find("\nrailsan_clean_fraction 0.5\n"), std::string::npos) << m;
  EXPECT_NE(m.find("\nrailsan_agent_reward{agent=\"9\"} 0.125\n"), std::string::npos) << m;
  EXPECT_EQ(m.find("railsan_lockstep_round_trip_seconds"), std::string::npos);  // no server status yet
}

TEST_F(View, TheWakeIsTheCleanedFootprintOfTheRobotThatCleanedLastAndTheFrameHasTheMapsSize) {
  state_.on_result(result(5, 1, 0.0));  // robot 0 cleans rows 0-1, cols 0-1
  auto r = result(9, 1, 0.0);
  r.cleaned = cv::Rect(1, 1, 3, 2);  // robot 1: rows 1-2, cols 1-3
  state_.on_result(r);
  const auto s = state_.state_json(true, false);
  // base64 of 12 bytes: the wake row-major, 1 = robot 0, 2 = robot 1.
  const std::string wake = s["grid"]["wake"];
  EXPECT_EQ(wake, "AQEAAAECAgIAAgIC");  // 01 01 00 00 / 01 02 02 02 / 00 02 02 02
  const std::vector<std::uint8_t> png = state_.frame_png(2);
  ASSERT_GT(png.size(), 24u);
  EXPECT_EQ(png[19], 8u);   // IHDR width 4 cells x 2 px
  EXPECT_EQ(png[23], 6u);   // height 3 cells x 2 px
}

TEST_F(View, ANewMapIsANewRunAndForgetsTheOldOne) {
  state_.on_frame(frame(3, 0.5));
  protocol::StationMapSample next = map_;
  next.run_id = 8;
  state_.on_map(next);
  const auto s = state_.state_json(false, true);
  EXPECT_EQ(s["run_id"], "00000008");
  EXPECT_TRUE(s["frame"].is_null());
  EXPECT_TRUE(s["robots"].empty());
  EXPECT_TRUE(s["episodes"].empty());
}

}  // namespace
}  // namespace railsan::dashboard
