// The calibration the defaults promise (docs/simulation.md): on the default station, no robots do
// not reach 98% clean within 400 steps, while a greedy team of 8 does in most episodes.
#include <gtest/gtest.h>

#include "mapio/map_loader.h"
#include "runner/in_process.h"

namespace railsan::runner {
namespace {

RunOptions defaults(int robots, int episodes) {
  RunOptions o;
  o.map = std::make_shared<const sim::StationMap>(
      mapio::load_station_map(std::string(RAILSAN_SOURCE_DATA_DIR) + "/maps/termini/termini.yaml"));
  o.robots = robots;
  o.policy = "greedy";
  o.episodes = episodes;
  o.seed = 2026;  // not a seed the calibration was tuned on (docs used seed 1)
  return o;
}

TEST(DefaultCalibration, WithoutRobotsTheStationIsNotCleanAfter400Steps) {
  const RunResult r = run_in_process(defaults(0, 8), nullptr, nullptr, nullptr);
  ASSERT_EQ(r.episodes.size(), 8u);
  for (const auto& e : r.episodes) {
    EXPECT_FALSE(e.reached_goal);
    EXPECT_EQ(e.steps, 400);
    EXPECT_LT(e.clean_fraction, 0.95);  // not even close: the film of contamination stays
  }
}

TEST(DefaultCalibration, EightGreedyRobotsCleanItInMostEpisodes) {
  const RunResult r = run_in_process(defaults(8, 8), nullptr, nullptr, nullptr);
  int reached = 0;
  for (const auto& e : r.episodes) reached += e.reached_goal;
  EXPECT_GE(reached, 6) << "of 8";
}

TEST(DefaultCalibration, MoreGreedyRobotsCleanFaster) {
  const RunResult two = run_in_process(defaults(2, 6), nullptr, nullptr, nullptr);
  const RunResult eight = run_in_process(defaults(8, 6), nullptr, nullptr, nullptr);
  double steps2 = 0, steps8 = 0;
  for (int i = 0; i < 6; ++i) {
    steps2 += two.episodes[i].steps;
    steps8 += eight.episodes[i].steps;
    // Same seeds, same clusters: the larger team never leaves more behind.
    EXPECT_GE(eight.episodes[i].clean_fraction + 1e-9, std::min(two.episodes[i].clean_fraction, 0.98));
  }
  EXPECT_LT(steps8, 0.8 * steps2);
}

}  // namespace
}  // namespace railsan::runner
