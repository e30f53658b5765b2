// Each rule of common/sim/rules.h against values computed by hand (or by the formula written out
// independently here).
#include <cmath>
#include <numeric>

#include <gtest/gtest.h>

#include "sim/rules.h"
#include "sim_test_support.h"

namespace railsan::sim {
namespace {
using test::drawn_map;
using test::open_map;

TEST(MotionRule, StraightAndDiagonalMovesGoOneCell) {
  const auto map = open_map(5, 5);
  EXPECT_EQ(apply_move(*map, {2, 2}, Action::N), (Cell{1, 2}));
  EXPECT_EQ(apply_move(*map, {2, 2}, Action::E), (Cell{2, 3}));
  EXPECT_EQ(apply_move(*map, {2, 2}, Action::S), (Cell{3, 2}));
  EXPECT_EQ(apply_move(*map, {2, 2}, Action::W), (Cell{2, 1}));
  EXPECT_EQ(apply_move(*map, {2, 2}, Action::NE), (Cell{1, 3}));
  EXPECT_EQ(apply_move(*map, {2, 2}, Action::SE), (Cell{3, 3}));
  EXPECT_EQ(apply_move(*map, {2, 2}, Action::SW), (Cell{3, 1}));
  EXPECT_EQ(apply_move(*map, {2, 2}, Action::NW), (Cell{1, 1}));
}

TEST(MotionRule, MoveOntoObstacleLeavesRobotInPlace) {
  const auto map = drawn_map({".....",
                              "..#..",
                              "....."});
  EXPECT_EQ(apply_move(*map, {2, 2}, Action::N), (Cell{2, 2}));
  EXPECT_EQ(apply_move(*map, {1, 1}, Action::E), (Cell{1, 1}));
  EXPECT_EQ(apply_move(*map, {0, 1}, Action::SE), (Cell{0, 1}));
}

TEST(MotionRule, MoveOffTheMapLeavesRobotInPlace) {
  const auto map = open_map(3, 4);
  EXPECT_EQ(apply_move(*map, {0, 0}, Action::N), (Cell{0, 0}));
  EXPECT_EQ(apply_move(*map, {0, 0}, Action::W), (Cell{0, 0}));
  EXPECT_EQ(apply_move(*map, {0, 0}, Action::NW), (Cell{0, 0}));
  EXPECT_EQ(apply_move(*map, {2, 3}, Action::SE), (Cell{2, 3}));
  EXPECT_EQ(apply_move(*map, {2, 3}, Action::E), (Cell{2, 3}));
  EXPECT_EQ(apply_move(*map, {0, 0}, Action::SE), (Cell{1, 1}));
}

TEST(MotionRule, DiagonalMayPassBetweenCornerTouchingObstacles) {
  // Only the destination is checked (documented in rules.h).
  const auto map = drawn_map({"...",
                              "..#",
                              ".#."});
  EXPECT_EQ(apply_move(*map, {2, 2}, Action::NW), (Cell{1, 1}));
}

TEST(FootprintRule, SquareOfSide2rPlus1ClippedToTheMap) {
  EXPECT_EQ(footprint_rect({2, 2}, 1, 5, 5), cv::Rect(1, 1, 3, 3));
  EXPECT_EQ(footprint_rect({0, 0}, 1, 5, 5), cv::Rect(0, 0, 2, 2));
  EXPECT_EQ(footprint_rect({4, 2}, 2, 5, 5), cv::Rect(0, 2, 5, 3));
  EXPECT_EQ(footprint_rect({3, 3}, 0, 5, 5), cv::Rect(3, 3, 1, 1));
  const cv::Mat1b x = footprint_mask({0, 4}, 1, 3, 5);
  EXPECT_EQ(cv::countNonZero(x), 4);  // (0,3) (0,4) (1,3) (1,4)
  EXPECT_EQ(x(1, 3), 1);
  EXPECT_EQ(x(2, 4), 0);
}

TEST(CleaningRule, Eq1SumsThePriorityUnderTheFootprintThenZeroesIt) {
  cv::Mat1f s = (cv::Mat1f(3, 4) << 0.1f, 0.2f, 0.3f, 0.9f,
                                    0.0f, 0.5f, 0.25f, 0.9f,
                                    1.0f, 0.0f, 0.125f, 0.9f);
  const cv::Rect fp = footprint_rect({1, 1}, 1, 3, 4);  // columns 0..2
  // 0.1 + 0.2 + 0.3 + 0 + 0.5 + 0.25 + 1 + 0 + 0.125 = 2.475
  EXPECT_NEAR(cumulative_priority(s, fp), 2.475, 1e-6);
  EXPECT_NEAR(clean_footprint(s, fp), 2.475, 1e-6);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) EXPECT_EQ(s(r, c), 0.0f) << r << "," << c;
    EXPECT_EQ(s(r, 3), 0.9f);  // outside the footprint: untouched
  }
  EXPECT_EQ(clean_footprint(s, fp), 0.0);  // nothing left the second time
}

TEST(RewardRule, Eq2IsCpWhenPositiveElseThePenalty) {
  EXPECT_DOUBLE_EQ(reward_for(2.475, -2.0), 2.475);
  EXPECT_DOUBLE_EQ(reward_for(0.0, -2.0), -2.0);
  EXPECT_DOUBLE_EQ(reward_for(1e-9, -2.0), 1e-9);
  EXPECT_DOUBLE_EQ(reward_for(0.0, -0.5), -0.5);
}

double gaussian_weight(int i, double sigma) { return std::exp(-(i * i) / (2.0 * sigma * sigma)); }

TEST(SpreadingRule, KernelIsTheNormalisedGaussianTruncatedAtThreeSigma) {
  const cv::Mat1f k = spreading_kernel(0.9);
  ASSERT_EQ(k.rows, 7);  // ceil(3 * 0.9) = 3 cells each side
  double norm = 0.0;
  for (int i = -3; i <= 3; ++i) norm += gaussian_weight(i, 0.9);
  for (int i = -3; i <= 3; ++i) EXPECT_NEAR(k(i + 3, 0), gaussian_weight(i, 0.9) / norm, 1e-7);
  EXPECT_NEAR(k(3, 0), 0.443289, 1e-6);  // 1 / (1 + 2 (e^-0.617 + e^-2.469 + e^-5.556))
}

TEST(SpreadingRule, ImpulseSpreadsAsTheOuterProductAndKeepsItsMass) {
  const auto map = open_map(15, 15);
  cv::Mat1f s(15, 15, 0.0f);
  s(7, 7) = 1.0f;
  const cv::Mat1f k = spreading_kernel(0.9);
  spread(s, *map, k);
  EXPECT_NEAR(s(7, 7), k(3, 0) * k(3, 0), 1e-7);        // peak attenuated: 0.1965
  EXPECT_NEAR(s(7, 8), k(3, 0) * k(4, 0), 1e-7);
  EXPECT_NEAR(s(5, 10), k(1, 0) * k(6, 0), 1e-7);
  EXPECT_EQ(s(7, 11), 0.0f);                            // beyond 3 cells: nothing
  EXPECT_NEAR(cv::sum(s)[0], 1.0, 1e-6);                // interior: mass preserved
  EXPECT_LT(s(7, 7), 0.2f);
  EXPECT_EQ(cv::countNonZero(s), 49);                   // widened to 7 x 7 cells
}

TEST(SpreadingRule, ObstaclesGoBackToZeroAndWhatFlowedIntoThemIsLost) {
  auto drawn = drawn_map({".......",
                          ".......",
                          ".......",
                          "....#..",
                          ".......",
                          ".......",
                          "......."});
  cv::Mat1f s(7, 7, 0.0f);
  s(3, 3) = 1.0f;
  const cv::Mat1f k = spreading_kernel(0.9);
  spread(s, *drawn, k);
  EXPECT_EQ(s(3, 4), 0.0f);
  EXPECT_NEAR(cv::sum(s)[0], 1.0 - k(3, 0) * k(4, 0), 1e-6);
}

TEST(SpreadingRule, TheMapEdgeIsAWall) {
  const auto map = open_map(9, 9);
  cv::Mat1f s(9, 9, 0.0f);
  s(0, 0) = 1.0f;
  const cv::Mat1f k = spreading_kernel(0.9);
  spread(s, *map, k);
  const double kept_1d = k(3, 0) + k(4, 0) + k(5, 0) + k(6, 0);  // the half of the kernel on the map
  EXPECT_NEAR(cv::sum(s)[0], kept_1d * kept_1d, 1e-6);
}

TEST(SpreadingRule, RepeatedSpreadingWidensAndAttenuates) {
  const auto map = open_map(41, 41);
  cv::Mat1f s(41, 41, 0.0f);
  s(20, 20) = 1.0f;
  const cv::Mat1f k = spreading_kernel(0.9);
  float previous_peak = 1.0f;
  int previous_area = 1;
  for (int i = 0; i < 5; ++i) {
    spread(s, *map, k);
    double max = 0;
    cv::minMaxLoc(s, nullptr, &max);
    EXPECT_LT(static_cast<float>(max), previous_peak);
    EXPECT_GT(cv::countNonZero(s > 1e-4f), previous_area);
    previous_peak = static_cast<float>(max);
    previous_area = cv::countNonZero(s > 1e-4f);
  }
  // Five convolutions: variance 5 * 0.81 per axis, so the peak is about 1 / (2 pi 4.05) = 0.0393.
  EXPECT_NEAR(previous_peak, 1.0 / (2.0 * M_PI * 4.05), 0.003);
}

TEST(ClusterDeposit, StampIsAGaussianCutAtTheRadius) {
  const cv::Mat1f stamp = cluster_stamp(1.0, 1.25, 5.0);
  ASSERT_EQ(stamp.rows, 11);
  EXPECT_FLOAT_EQ(stamp(5, 5), 1.0f);
  EXPECT_NEAR(stamp(5, 6), std::exp(-1.0 / 3.125), 1e-6);   // d = 1
  EXPECT_NEAR(stamp(8, 9), std::exp(-25.0 / 3.125), 1e-7);  // d = 5 (3, 4): on the radius
  EXPECT_EQ(stamp(9, 9), 0.0f);                             // d^2 = 32 > 25: cut
  EXPECT_EQ(stamp(0, 0), 0.0f);
  EXPECT_FLOAT_EQ(cluster_stamp(0.5, 1.25, 5.0)(5, 5), 0.5f);
}

TEST(ClusterDeposit, KeepsTheLargerValueAndSkipsObstacles) {
  const auto map = drawn_map({".....",
                              "..#..",
                              "....."});
  cv::Mat1f s(3, 5, 0.0f);
  s(2, 2) = 0.4f;  // below the deposit at the centre: raised to it
  s(2, 3) = 0.9f;  // above the deposit next to it: kept
  const cv::Mat1f stamp = cluster_stamp(1.0, 1.0, 1.0);  // 3 x 3: 1 in the centre, e^-0.5 beside it
  deposit(s, *map, stamp, {2, 2});
  EXPECT_FLOAT_EQ(s(2, 2), 1.0f);
  EXPECT_FLOAT_EQ(s(2, 3), 0.9f);
  EXPECT_NEAR(s(2, 1), std::exp(-0.5), 1e-6);
  EXPECT_EQ(s(1, 2), 0.0f);  // obstacle
  EXPECT_EQ(s(1, 1), 0.0f);  // diagonal d^2 = 2 > 1: outside the radius
  deposit(s, *map, stamp, {0, 0});  // clipped at the corner without going off the map
  EXPECT_FLOAT_EQ(s(0, 0), 1.0f);
}

TEST(CleanDefinition, ACellIsCleanAtOrBelowTheThreshold) {
  EXPECT_TRUE(is_clean(0.0f, 0.05));
  EXPECT_TRUE(is_clean(0.05f, 0.05));
  EXPECT_FALSE(is_clean(0.0501f, 0.05));
  EXPECT_FALSE(is_clean(1e-6f, 0.0));
}

TEST(Metrics, CleanFractionOverFreeCellsAndPriorityLeft) {
  const auto map = drawn_map({"..#",
                              "..#"});
  cv::Mat1f s = (cv::Mat1f(2, 3) << 0.0f, 0.05f, 0.0f,
                                    0.5f, 1.0f, 0.0f);
  const Metrics m = measure(s, map->free_cells(), 0.05);
  EXPECT_EQ(m.free_cells, 4u);
  EXPECT_EQ(m.clean_cells, 2u);
  EXPECT_DOUBLE_EQ(m.clean_fraction, 0.5);
  EXPECT_NEAR(m.priority_left, 1.55, 1e-6);
}

}  // namespace
}  // namespace railsan::sim
