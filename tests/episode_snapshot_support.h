#pragma once
// The case-study-2 world of the snapshot tests (sim_test, server_state_test): a station with
// obstacles, a moving crowd, a team of different bodies, a scripted action stream, and the checks
// that two episodes are in the same state and play on identically.
#include <bit>
#include <cstdint>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "sim/episode.h"
#include "base/rng.h"
#include "sim_test_support.h"

namespace railsan::test {

inline std::shared_ptr<const sim::StationMap> snapshot_station() {
  static const auto map = drawn_map({
      "........................",
      "..####........####......",
      "..####........####......",
      "........................",
      "........##..............",
      "........##.......#......",
      "........................",
      "...............#####....",
      "........................",
      ".###....................",
      ".###.........##.........",
      "........................",
      "......#.................",
      "......#.........###.....",
      "........................",
      "........................",
  });
  return map;
}

// Case study 2: 30 clusters walking about, a WiFi update every 15 steps, spreading every 2 steps.
// Their groups are heavy (0.1 per person) so that the small station stays dirty for the tests' steps.
inline sim::SimConfig moving_crowd_world() {
  sim::SimConfig c;
  c.clusters.count = 30;
  c.crowd.moving = true;
  c.crowd.deposit_per_person = 0.1;
  c.crowd.update_period_steps = 15;
  c.spreading.period_steps = 2;
  return c;
}

// Four robots, no two alike: footprints 0..2, speeds 1..3.
inline std::vector<sim::RobotBody> mixed_team() { return {{1, 1}, {0, 2}, {2, 1}, {1, 3}}; }

// A reproducible action per robot per step; about one in eight is missing (an idle robot).
class ActionScript {
 public:
  explicit ActionScript(std::uint64_t seed) : rng_(seed) {}
  std::vector<std::optional<sim::Action>> next(int robots) {
    std::vector<std::optional<sim::Action>> actions;
    for (int i = 0; i < robots; ++i) {
      if (rng_.below(8) == 0) {
        actions.emplace_back(std::nullopt);
      } else {
        actions.emplace_back(static_cast<sim::Action>(rng_.below(sim::kActionCount)));
      }
    }
    return actions;
  }

 private:
  base::Rng rng_;
};

// Plays `steps` steps of `script` (fewer if the episode ends).
inline void play(sim::Episode& episode, ActionScript& script, int steps) {
  for (int i = 0; i < steps && !episode.done(); ++i) episode.step(script.next(episode.robot_count()));
}

// Same size, type and bytes: floats compared bit for bit, not by value.
inline bool same_bits(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  for (int r = 0; r < a.rows; ++r) {
    if (std::memcmp(a.ptr(r), b.ptr(r), a.cols * a.elemSize()) != 0) return false;
  }
  return true;
}

inline std::uint64_t bits(double v) { return std::bit_cast<std::uint64_t>(v); }

inline void expect_same_snapshot(const sim::EpisodeSnapshot& a, const sim::EpisodeSnapshot& b) {
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.robots, b.robots);
  EXPECT_EQ(a.bodies, b.bodies);
  EXPECT_TRUE(same_bits(a.priority, b.priority)) << "the heatmaps differ";
  EXPECT_TRUE(same_bits(a.wake, b.wake)) << "the wakes differ";
  EXPECT_EQ(a.crowd.rng, b.crowd.rng);
  EXPECT_EQ(a.crowd.clusters, b.crowd.clusters);
  EXPECT_EQ(bits(a.crowd.reduction), bits(b.crowd.reduction));
  EXPECT_EQ(a.done, b.done);
  EXPECT_EQ(a.reached_goal, b.reached_goal);
}

inline void expect_same_outcome(const sim::StepOutcome& a, const sim::StepOutcome& b) {
  EXPECT_EQ(a.step, b.step);
  ASSERT_EQ(a.robots.size(), b.robots.size());
  for (std::size_t i = 0; i < a.robots.size(); ++i) {
    SCOPED_TRACE("robot " + std::to_string(i));
    EXPECT_EQ(a.robots[i].position, b.robots[i].position);
    EXPECT_EQ(a.robots[i].moved, b.robots[i].moved);
    EXPECT_EQ(a.robots[i].acted, b.robots[i].acted);
    EXPECT_EQ(bits(a.robots[i].cp), bits(b.robots[i].cp));
    EXPECT_EQ(bits(a.robots[i].reward), bits(b.robots[i].reward));
    EXPECT_EQ(a.robots[i].cleaned, b.robots[i].cleaned);
  }
  EXPECT_EQ(a.metrics.free_cells, b.metrics.free_cells);
  EXPECT_EQ(a.metrics.clean_cells, b.metrics.clean_cells);
  EXPECT_EQ(bits(a.metrics.clean_fraction), bits(b.metrics.clean_fraction));
  EXPECT_EQ(bits(a.metrics.priority_left), bits(b.metrics.priority_left));
  EXPECT_EQ(a.done, b.done);
  EXPECT_EQ(a.reached_goal, b.reached_goal);
}

// Plays the same `steps` further steps of a script seeded `script_seed` on both episodes (fewer if
// they end) and expects every outcome, and then the whole state, to be bit-identical. Returns the
// number of steps played.
inline int expect_same_continuation(sim::Episode& original, sim::Episode& restored, std::uint64_t script_seed,
                                    int steps) {
  ActionScript script(script_seed);
  int played = 0;
  for (; played < steps && !original.done(); ++played) {
    const auto actions = script.next(original.robot_count());
    SCOPED_TRACE("step " + std::to_string(original.steps_taken() + 1));
    EXPECT_FALSE(restored.done());
    if (restored.done()) break;
    expect_same_outcome(original.step(actions), restored.step(actions));
    if (::testing::Test::HasFailure()) break;  // one diverging step is enough to report
  }
  EXPECT_EQ(original.done(), restored.done());
  expect_same_snapshot(original.snapshot(), restored.snapshot());
  return played;
}

}  // namespace railsan::test
