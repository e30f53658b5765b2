// The baseline policies on hand-made heatmaps.
#include <set>

#include <gtest/gtest.h>

#include "policy/greedy_policy.h"
#include "policy/policy.h"
#include "policy/random_policy.h"
#include "sim_test_support.h"

namespace railsan::policy {
namespace {
using sim::Action;
using test::drawn_map;
using test::open_map;

TEST(GreedyPolicy, MovesTowardsTheNeighbourWhoseFootprintHoldsMostPriority) {
  const auto map = open_map(7, 7);
  cv::Mat1f s(7, 7, 0.0f);
  // From (3,3) a footprint of radius 1 reaches (1,5) only after NE, (1,1) only after NW and (5,1)
  // only after SW.
  s(1, 5) = 0.6f;
  s(1, 1) = 0.5f;
  s(5, 1) = 0.4f;
  GreedyPolicy greedy;
  greedy.reset(1);
  EXPECT_EQ(greedy.act({s, *map, {3, 3}, 1, 0}), Action::NE);
  s(1, 1) = 0.9f;  // now NW is worth more
  EXPECT_EQ(greedy.act({s, *map, {3, 3}, 1, 0}), Action::NW);
}

TEST(GreedyPolicy, WithNothingInReachItFollowsThePriorityInView) {
  const auto map = open_map(21, 21);
  cv::Mat1f s(21, 21, 0.0f);
  s(10, 19) = 1.0f;  // 9 cells east: outside every footprint
  GreedyPolicy greedy(8);
  // Only destinations in column 11 (E, NE, SE) have it within their square view of radius 8
  // (columns 3..19); from column 10 or 9 the view ends at column 18 or 17. Ties among the three
  // are broken at random, so try several seeds.
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    greedy.reset(seed);
    const Action a = greedy.act({s, *map, {10, 10}, 1, 0});
    EXPECT_TRUE(a == Action::E || a == Action::NE || a == Action::SE) << static_cast<int>(a);
  }
}

TEST(GreedyPolicy, NeverChoosesABlockedMoveWhenAnotherMoves) {
  const auto map = drawn_map({"###",
                              "#..",
                              "###"});
  const cv::Mat1f s(3, 3, 0.0f);
  GreedyPolicy greedy;
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    greedy.reset(seed);
    EXPECT_EQ(greedy.act({s, *map, {1, 1}, 1, 0}), Action::E);
  }
}

TEST(GreedyPolicy, KeepsItsHeadingAcrossCleanFloor) {
  const auto map = open_map(30, 30);
  const cv::Mat1f s(30, 30, 0.0f);
  GreedyPolicy greedy;
  greedy.reset(5);
  const Action first = greedy.act({s, *map, {15, 15}, 1, 0});
  for (int i = 0; i < 5; ++i) EXPECT_EQ(greedy.act({s, *map, {15, 15}, 1, i + 1}), first);
}

TEST(RandomPolicy, UsesAllEightActionsAndRepeatsForASeed) {
  const auto map = open_map(3, 3);
  const cv::Mat1f s(3, 3, 0.0f);
  RandomPolicy a, b;
  a.reset(11);
  b.reset(11);
  std::set<Action> seen;
  for (int i = 0; i < 200; ++i) {
    const Action x = a.act({s, *map, {1, 1}, 1, i});
    EXPECT_EQ(x, b.act({s, *map, {1, 1}, 1, i}));
    seen.insert(x);
  }
  EXPECT_EQ(seen.size(), 8u);
}

TEST(PolicyFactory, KnowsRandomAndGreedyAndRefusesOthers) {
  EXPECT_EQ(make_policy("random")->name(), "random");
  EXPECT_EQ(make_policy("greedy")->name(), "greedy");
  try {
    make_policy("dqn-typo");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("greedy"), std::string::npos);
  }
}

}  // namespace
}  // namespace railsan::policy
