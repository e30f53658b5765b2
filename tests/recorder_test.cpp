// The episode recorder's running totals: each robot's return is the sum of its own rewards step by
// step (summed here from the steps' outcomes), the team's total the sum of all of them, and a
// resumed episode goes on from the totals it was saved with.
#include "runner/recorder.h"

#include <optional>
#include <vector>

#include <gtest/gtest.h>

#include "episode_snapshot_support.h"

namespace railsan::runner {
namespace {

constexpr std::uint64_t kSeed = 11;

// Plays `steps` scripted steps, recording each; adds every robot's reward to `sums`.
void record(sim::Episode& ep, EpisodeRecorder& recorder, test::ActionScript& script, int steps,
            std::vector<double>& sums) {
  for (int i = 0; i < steps && !ep.done(); ++i) {
    const auto actions = script.next(ep.robot_count());
    const sim::StepOutcome out = ep.step(actions);
    for (std::size_t k = 0; k < out.robots.size(); ++k) sums[k] += out.robots[k].reward;
    recorder.record_step(ep, out, actions);
  }
}

TEST(EpisodeRecorder, EachRobotsReturnIsTheSumOfItsRewardsAndTheTotalOfAll) {
  sim::Episode ep(test::snapshot_station(), test::moving_crowd_world(), test::mixed_team(), kSeed);
  EpisodeRecorder recorder(nullptr, 0, 1);
  recorder.begin(1, ep);
  ASSERT_EQ(recorder.robot_returns(), std::vector<double>(4, 0.0));
  test::ActionScript script(300);
  std::vector<double> sums(4, 0.0);
  record(ep, recorder, script, 40, sums);
  ASSERT_EQ(recorder.robot_returns().size(), 4u);
  double total = 0.0;
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(recorder.robot_returns()[k], sums[k]) << "robot " << k;
    total += sums[k];
  }
  EXPECT_NEAR(recorder.total_reward(), total, 1e-9);
  // Idling and blocked robots pay -2 a step: 40 steps of a random script cannot all have paid 0.
  EXPECT_NE(sums, std::vector<double>(4, 0.0));
  // A new episode starts from nothing.
  recorder.begin(2, ep);
  EXPECT_EQ(recorder.robot_returns(), std::vector<double>(4, 0.0));
  EXPECT_EQ(recorder.total_reward(), 0.0);
}

TEST(EpisodeRecorder, AResumedEpisodeGoesOnFromItsSavedReturnsOrFromZeroWhenTheStateHadNone) {
  sim::Episode ep(test::snapshot_station(), test::moving_crowd_world(), test::mixed_team(), kSeed);
  EpisodeRecorder recorder(nullptr, 0, 1);
  recorder.resume(3, -10.5, {1.0, -2.0, 3.5, -13.0}, 4);
  test::ActionScript script(301);
  std::vector<double> sums{1.0, -2.0, 3.5, -13.0};
  record(ep, recorder, script, 10, sums);
  EXPECT_EQ(recorder.robot_returns(), sums);
  EpisodeRecorder older(nullptr, 0, 1);
  older.resume(3, -10.5, {}, 4);  // a state saved before the returns were kept
  EXPECT_EQ(older.robot_returns(), std::vector<double>(4, 0.0));
  EXPECT_EQ(older.total_reward(), -10.5);
}

}  // namespace
}  // namespace railsan::runner
