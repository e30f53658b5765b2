// Episode snapshots: a restored episode continues bit for bit as the original, from any step (a
// spreading step, a WiFi update step, the start, the end), and every kind of snapshot that does
// not fit the map or the config is refused with a message naming the problem.
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "episode_snapshot_support.h"
#include "sim/episode.h"

namespace railsan::sim {
namespace {
using test::ActionScript;
using test::expect_same_continuation;
using test::expect_same_snapshot;
using test::mixed_team;
using test::moving_crowd_world;
using test::snapshot_station;

constexpr std::uint64_t kSeed = 7;

Episode played_for(int steps) {
  Episode ep(snapshot_station(), moving_crowd_world(), mixed_team(), kSeed);
  ActionScript script(100);
  test::play(ep, script, steps);
  EXPECT_EQ(ep.steps_taken(), steps) << "the episode ended early; the test needs a longer one";
  return ep;
}

// k = 29: the next step (30) both spreads (psi = 2) and is a WiFi update (every 15 steps); k = 30:
// the last step did both; k = 44: the next step is an update but no spreading; k = 0: the start.
class ContinuesBitForBit : public ::testing::TestWithParam<int> {};

TEST_P(ContinuesBitForBit, FromAStepThatIsOrPrecedesASpreadingAndAnUpdateStep) {
  const int k = GetParam();
  Episode original = played_for(k);
  const EpisodeSnapshot snap = original.snapshot();
  Episode restored = Episode::restore(snapshot_station(), moving_crowd_world(), snap);
  expect_same_snapshot(restored.snapshot(), snap);
  EXPECT_EQ(restored.steps_taken(), k);
  EXPECT_EQ(test::bits(restored.metrics().priority_left), test::bits(original.metrics().priority_left));
  EXPECT_EQ(restored.metrics().clean_cells, original.metrics().clean_cells);
  EXPECT_EQ(restored.crowd().present(), original.crowd().present());
  // 60 steps cross spreading steps and at least three updates.
  EXPECT_EQ(expect_same_continuation(original, restored, 200, 60), 60);
}

INSTANTIATE_TEST_SUITE_P(AtStep, ContinuesBitForBit, ::testing::Values(0, 1, 29, 30, 44));

TEST(Snapshot, AnEpisodeRebuiltFromTheSameSeedStartsAndHeatmapDivergesWithoutTheCrowdState) {
  // The continuation check can fail: without the crowd's walk and random state the same robots on
  // the same heatmap play a different episode.
  Episode original = played_for(29);
  const EpisodeSnapshot snap = original.snapshot();
  Episode rebuilt(snapshot_station(), moving_crowd_world(), snap.robots, snap.bodies, kSeed);
  rebuilt.restore_priority(snap.priority);
  ActionScript script(200);
  for (int i = 0; i < 30; ++i) {
    const auto actions = script.next(original.robot_count());
    original.step(actions);
    rebuilt.step(actions);
  }
  EXPECT_FALSE(test::same_bits(original.priority(), rebuilt.priority()));
  EXPECT_NE(original.crowd().state(), rebuilt.crowd().state());
}

TEST(Snapshot, IsADeepCopy) {
  Episode ep = played_for(10);
  const EpisodeSnapshot snap = ep.snapshot();
  const cv::Mat1f before = snap.priority.clone();
  ActionScript script(5);
  test::play(ep, script, 5);
  EXPECT_TRUE(test::same_bits(snap.priority, before));
  EXPECT_FALSE(test::same_bits(snap.priority, ep.priority()));
}

TEST(Snapshot, AnEpisodeOverAtItsLastStepRestoresOver) {
  SimConfig c = moving_crowd_world();
  c.episode.max_steps = 20;
  Episode ep(snapshot_station(), c, mixed_team(), kSeed);
  ActionScript script(3);
  test::play(ep, script, 20);
  ASSERT_TRUE(ep.done());
  ASSERT_FALSE(ep.reached_goal());
  Episode restored = Episode::restore(snapshot_station(), c, ep.snapshot());
  EXPECT_TRUE(restored.done());
  EXPECT_FALSE(restored.reached_goal());
  const std::vector<Action> stay(4, Action::N);
  EXPECT_THROW(restored.step(stay), std::logic_error);
}

TEST(Snapshot, AnEpisodeThatReachedTheGoalRestoresReached) {
  SimConfig c;
  c.clusters.probability = 0.0;  // nothing to clean: the goal is met at step 0
  Episode ep(snapshot_station(), c, mixed_team(), kSeed);
  ASSERT_TRUE(ep.reached_goal());
  Episode restored = Episode::restore(snapshot_station(), c, ep.snapshot());
  EXPECT_TRUE(restored.done());
  EXPECT_TRUE(restored.reached_goal());
}

// A snapshot at step 30 of the moving-crowd episode, broken by `breakage`, must be refused with a
// message holding `expected`.
struct Breakage {
  std::string name;
  std::function<void(EpisodeSnapshot&)> apply;
  std::string expected;
};

class BadSnapshot : public ::testing::TestWithParam<Breakage> {};

TEST_P(BadSnapshot, IsRefusedNamingTheProblem) {
  const Breakage& b = GetParam();
  EpisodeSnapshot snap = played_for(30).snapshot();
  ASSERT_NO_THROW(Episode::restore(snapshot_station(), moving_crowd_world(), snap));
  b.apply(snap);
  try {
    Episode::restore(snapshot_station(), moving_crowd_world(), snap);
    ADD_FAILURE() << "restored a snapshot with " << b.name;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(b.expected), std::string::npos) << e.what();
  }
}

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// (1, 2) is an obstacle of snapshot_station(); the map is 16 x 24 and the team has four robots.
INSTANTIATE_TEST_SUITE_P(
    EachKind, BadSnapshot,
    ::testing::Values(
        Breakage{"bodies_missing", [](EpisodeSnapshot& s) { s.bodies.pop_back(); }, "has 4 robots but 3 bodies"},
        Breakage{"robot_off_the_map", [](EpisodeSnapshot& s) { s.robots[1] = {-1, 3}; },
                 "robot 1 is at (-1, 3), outside the 16 x 24 map"},
        Breakage{"robot_on_an_obstacle", [](EpisodeSnapshot& s) { s.robots[2] = {1, 2}; },
                 "robot 2 is at (1, 2), an obstacle"},
        Breakage{"body_too_fast", [](EpisodeSnapshot& s) { s.bodies[3].speed_cells = 0; },
                 "robot 3: speed 0 is outside 1..5"},
        Breakage{"body_too_wide", [](EpisodeSnapshot& s) { s.bodies[0].footprint_radius_cells = 11; },
                 "robot 0: footprint radius 11 is outside 0..10"},
        Breakage{"step_negative", [](EpisodeSnapshot& s) { s.step = -1; }, "step -1, outside 0..400"},
        Breakage{"step_past_the_end", [](EpisodeSnapshot& s) { s.step = 401; }, "step 401, outside 0..400"},
        Breakage{"heatmap_of_another_size", [](EpisodeSnapshot& s) { s.priority = cv::Mat1f(15, 24, 0.0f); },
                 "heatmap is 15 x 24, the map is 16 x 24"},
        Breakage{"heatmap_missing", [](EpisodeSnapshot& s) { s.priority = cv::Mat1f(); },
                 "heatmap is 0 x 0"},
        Breakage{"heatmap_nan", [](EpisodeSnapshot& s) { s.priority(3, 4) = kNaN; },
                 "heatmap cell (3, 4) = nan is outside [0, 1]"},
        Breakage{"heatmap_above_one", [](EpisodeSnapshot& s) { s.priority(3, 4) = 1.5f; },
                 "heatmap cell (3, 4) = 1.5 is outside [0, 1]"},
        Breakage{"heatmap_negative", [](EpisodeSnapshot& s) { s.priority(0, 0) = -0.25f; },
                 "heatmap cell (0, 0) = -0.25 is outside [0, 1]"},
        Breakage{"heatmap_on_an_obstacle", [](EpisodeSnapshot& s) { s.priority(1, 2) = 0.5f; },
                 "heatmap cell (1, 2) is an obstacle but holds 0.5"},
        Breakage{"wake_of_another_size", [](EpisodeSnapshot& s) { s.wake = cv::Mat1b(16, 23, uchar{0}); },
                 "the wake is 16 x 23, the map is 16 x 24"},
        Breakage{"wake_names_a_fifth_robot", [](EpisodeSnapshot& s) { s.wake(5, 5) = 5; },
                 "wake cell (5, 5) names robot 4 of a team of 4"},
        Breakage{"wake_on_an_obstacle", [](EpisodeSnapshot& s) { s.wake(1, 2) = 1; },
                 "wake cell (1, 2) is an obstacle but names robot 0"},
        Breakage{"done_too_early", [](EpisodeSnapshot& s) { s.done = true; },
                 "the snapshot says done = true, reached_goal = false, but at step 30 of 400"},
        Breakage{"goal_claimed", [](EpisodeSnapshot& s) { s.done = s.reached_goal = true; },
                 "reached_goal = true, but"},
        Breakage{"cluster_on_an_obstacle", [](EpisodeSnapshot& s) { s.crowd.clusters[4].cell = {1, 2}; },
                 "cluster 4 is at (1, 2), which is not a free cell"},
        Breakage{"cluster_off_the_map", [](EpisodeSnapshot& s) { s.crowd.clusters[0].cell = {16, 0}; },
                 "cluster 0 is at (16, 0), which is not a free cell of the 16 x 24 map"},
        Breakage{"cluster_heading", [](EpisodeSnapshot& s) { s.crowd.clusters[2].heading = 8; },
                 "cluster 2 has heading 8, outside 0..7"},
        Breakage{"cluster_heading_negative", [](EpisodeSnapshot& s) { s.crowd.clusters[2].heading = -1; },
                 "cluster 2 has heading -1, outside 0..7"},
        Breakage{"cluster_rank_one", [](EpisodeSnapshot& s) { s.crowd.clusters[3].rank = 1.0; },
                 "cluster 3 has rank 1, outside [0, 1)"},
        Breakage{"cluster_people_zero", [](EpisodeSnapshot& s) { s.crowd.clusters[1].people = 0; },
                 "cluster 1 holds 0 people, outside 1..10 (crowd.max_people)"},
        Breakage{"cluster_people_too_many", [](EpisodeSnapshot& s) { s.crowd.clusters[1].people = 11; },
                 "cluster 1 holds 11 people, outside 1..10 (crowd.max_people)"},
        Breakage{"crowd_reduction", [](EpisodeSnapshot& s) { s.crowd.reduction = 1.5; },
                 "the crowd's reduction 1.5 is outside [0, 1]"},
        Breakage{"crowd_random_state_zero", [](EpisodeSnapshot& s) { s.crowd.rng = {}; },
                 "the crowd's random state is all zero"}),
    [](const ::testing::TestParamInfo<Breakage>& p) { return p.param.name; });

TEST(BadSnapshot, AStepPastAnotherConfigsEndIsRefused) {
  SimConfig shorter = moving_crowd_world();
  shorter.episode.max_steps = 20;
  const EpisodeSnapshot snap = played_for(30).snapshot();
  try {
    Episode::restore(snapshot_station(), shorter, snap);
    ADD_FAILURE() << "restored step 30 of a 20-step episode";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("step 30, outside 0..20 (episode.max_steps)"), std::string::npos) << e.what();
  }
}

TEST(BadSnapshot, ARefusedCrowdLeavesTheCrowdUntouched) {
  Episode ep = played_for(30);
  const CrowdState before = ep.crowd().state();
  CrowdState bad = before;
  bad.clusters.back().rank = -0.5;
  Crowd crowd = ep.crowd();
  EXPECT_THROW(crowd.restore(bad, *snapshot_station()), std::invalid_argument);
  EXPECT_EQ(crowd.state(), before);
}

}  // namespace
}  // namespace railsan::sim
