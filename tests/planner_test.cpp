// The path-following baselines on hand-made stations: the shared shortest paths (grid_paths), the
// priority planner and the area-split coverage sweep; and the lookahead against greedy.
#include <chrono>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mapio/map_loader.h"
#include "grid/grid_paths.h"
#include "policy/greedy_policy.h"
#include "policy/lookahead_policy.h"
#include "policy/planner_policy.h"
#include "policy/sweep_policy.h"
#include "sim/episode.h"
#include "sim/rules.h"
#include "sim_test_support.h"

namespace railsan::policy {
namespace {
using grid::DistanceField;
using grid::kUnreachable;
using grid::wander;
using sim::Action;
using sim::Cell;
using test::drawn_map;
using test::open_map;

// A team on a hand-made station, stepped the way Episode steps it (all moves from the same
// observation, then cleaning in ascending index), without clusters or spreading.
struct TeamRun {
  std::shared_ptr<const sim::StationMap> map;
  cv::Mat1f priority;
  std::vector<Cell> robots;
  int radius = 1;
  int steps = 0;

  std::vector<Action> actions(std::vector<Policy*> policies) const {
    std::vector<Action> out;
    for (std::size_t i = 0; i < robots.size(); ++i)
      out.push_back(policies[i]->act({priority, *map, robots[i], radius, steps, static_cast<int>(i), robots}));
    return out;
  }
  // One step; returns the footprint each robot cleaned.
  std::vector<cv::Rect> step(std::vector<Policy*> policies) {
    const std::vector<Action> a = actions(policies);
    for (std::size_t i = 0; i < robots.size(); ++i) robots[i] = sim::apply_move(*map, robots[i], a[i]);
    std::vector<cv::Rect> cleaned;
    for (const Cell& r : robots) {
      cleaned.push_back(sim::footprint_rect(r, radius, map->rows(), map->cols()));
      sim::clean_footprint(priority, cleaned.back());
    }
    ++steps;
    return cleaned;
  }
};

// ---- grid_paths ----------------------------------------------------------------------------

TEST(GridPaths, StepsAroundAWallMatchTheHandCount) {
  // The wall in column 2 leaves one gap, at (4,2): every cell right of it is 4 steps to the gap
  // (diagonally from (3,1)) plus its Chebyshev distance from the gap.
  const auto map = drawn_map({"..#...",
                              "..#...",
                              "..#...",
                              "..#...",
                              "......"});
  const int X = kUnreachable;
  const int expected[5][6] = {{0, 1, X, 8, 8, 8},
                              {1, 1, X, 7, 7, 7},
                              {2, 2, X, 6, 6, 7},
                              {3, 3, X, 5, 6, 7},
                              {4, 4, 4, 5, 6, 7}};
  DistanceField field;
  const Cell source{0, 0};
  field.compute(*map, std::span(&source, 1));
  for (int r = 0; r < 5; ++r)
    for (int c = 0; c < 6; ++c) EXPECT_EQ(field.steps_to({r, c}), expected[r][c]) << r << "," << c;
}

TEST(GridPaths, ADiagonalPassesBetweenObstaclesTouchingAtACorner) {
  const auto map = drawn_map({".#",
                              "#."});
  ASSERT_EQ(sim::apply_move(*map, {0, 0}, Action::SE), (Cell{1, 1}));  // the rule being mirrored
  DistanceField field;
  const Cell source{0, 0};
  field.compute(*map, std::span(&source, 1));
  EXPECT_EQ(field.steps_to({1, 1}), 1);
  const Cell target{1, 1};
  field.compute(*map, std::span(&target, 1));
  EXPECT_EQ(field.first_step_from({0, 0}), Action::SE);
}

TEST(GridPaths, CellsWithNoWayInAreUnreachable) {
  const auto map = drawn_map({".....",
                              ".###.",
                              ".#.#.",
                              ".###.",
                              "....."});
  DistanceField field;
  const Cell source{0, 0};
  field.compute(*map, std::span(&source, 1));
  EXPECT_EQ(field.steps_to({2, 2}), kUnreachable);   // free, but walled in on all 8 sides
  EXPECT_EQ(field.steps_to({1, 1}), kUnreachable);   // an obstacle
  EXPECT_EQ(field.steps_to({-1, 0}), kUnreachable);  // off the map
  EXPECT_EQ(field.steps_to({5, 0}), kUnreachable);
  EXPECT_EQ(field.steps_to({4, 4}), 7);  // round the ring: 3 along the top, 4 down column 4
  EXPECT_FALSE(field.first_step_from({2, 2}));  // no neighbour of the pocket is reached
  EXPECT_FALSE(field.first_step_from({0, 0}));  // already at the source
}

TEST(GridPaths, FirstStepsFollowAShortestPathPreferringStraightMoves) {
  const auto map = drawn_map({"..#...",
                              "..#...",
                              "..#...",
                              "..#...",
                              "......"});
  DistanceField field;
  const Cell target{0, 5};
  field.compute(*map, std::span(&target, 1));
  // From (0,0): E leaves 8 steps (it is no nearer the gap at (4,2)), S and SE leave 7 each; the
  // straight one wins the tie.
  EXPECT_EQ(field.first_step_from({0, 0}), Action::S);
  // Following first steps gets there in the hand-counted 8 moves (4 to the gap, 4 from it).
  Cell at{0, 0};
  int moves = 0;
  while (!(at == target) && moves < 20) {
    at = sim::apply_move(*map, at, *field.first_step_from(at));
    ++moves;
  }
  EXPECT_EQ(moves, 8);
}

TEST(GridPaths, StoppingAtTheRobotGivesTheSameFirstStepAsAFullSearch) {
  const auto map = drawn_map({"..#...",
                              "..#...",
                              "..#.#.",
                              "..#...",
                              "......"});
  const Cell target{0, 5};
  DistanceField full, stopped;
  full.compute(*map, std::span(&target, 1));
  for (int r = 0; r < 5; ++r)
    for (int c = 0; c < 6; ++c) {
      if (!map->free(r, c)) continue;
      stopped.compute(*map, std::span(&target, 1), Cell{r, c});
      EXPECT_EQ(stopped.first_step_from({r, c}), full.first_step_from({r, c})) << r << "," << c;
    }
  // And it does stop: along a corridor, 3 steps out, the far end is never counted.
  const auto corridor = open_map(1, 20);
  const Cell end{0, 0};
  stopped.compute(*corridor, std::span(&end, 1), Cell{0, 3});
  EXPECT_EQ(stopped.steps_to({0, 3}), 3);
  EXPECT_EQ(stopped.steps_to({0, 19}), kUnreachable);
}

// ---- planner ---------------------------------------------------------------------------------

TEST(PlannerPolicy, BlocksAreThreeFootprintsWide) {
  EXPECT_EQ(PlannerPolicy::block_side_cells(1), 9);
  EXPECT_EQ(PlannerPolicy::block_side_cells(0), 3);
  EXPECT_EQ(PlannerPolicy::block_side_cells(2), 15);
}

TEST(PlannerPolicy, TwoRobotsClaimDifferentHotBlocksAndNeitherFollowsTheOther) {
  // 9 x 27 cells = three 9 x 9 blocks side by side. Block 0 (columns 0-8) holds a 3 x 3 patch of
  // 0.5 around (4,4): value 4.5, target (4,4). Block 2 (columns 18-26) a patch of 0.4 around
  // (4,22): value 3.6, target (4,22). Block 1 is clean.
  // Robot 0 at (4,13): 9 steps to either target, scores 4.5/10 = 0.45 and 3.6/10 = 0.36: block 0.
  // Robot 1 at (4,12) is nearer block 0 (8 steps: 4.5/9 = 0.5 against 3.6/11 = 0.33 for block 2),
  // but robot 0 claimed it first, so robot 1 takes block 2.
  TeamRun run{open_map(9, 27), cv::Mat1f(9, 27, 0.0f), {{4, 13}, {4, 12}}};
  run.priority(cv::Rect(3, 3, 3, 3)).setTo(0.5f);
  run.priority(cv::Rect(21, 3, 3, 3)).setTo(0.4f);
  PlannerPolicy p0, p1;
  p0.reset(1);
  p1.reset(2);
  // Each walks straight along row 4 to its block, one column a step, and cleans it on arrival:
  // robot 0 at (4,4) after 9 steps, robot 1 at (4,22) after 10.
  for (int t = 1; t <= 10; ++t) {
    const Cell before0 = run.robots[0], before1 = run.robots[1];
    run.step({&p0, &p1});
    if (t <= 9) {
      EXPECT_EQ(run.robots[0], (Cell{4, 13 - t})) << "step " << t;
      EXPECT_LT(run.robots[0].col, before0.col);
    }
    EXPECT_EQ(run.robots[1], (Cell{4, 12 + t})) << "step " << t;
    EXPECT_GT(run.robots[1].col, before1.col);
  }
  EXPECT_EQ(cv::sum(run.priority)[0], 0.0);  // both blocks done
}

TEST(PlannerPolicy, EqualClaimsGoToTheFirstBlockInRowMajorOrder) {
  // Equal patches in blocks 0 and 2, 9 steps either way from (4,13): equal scores, block 0 wins.
  TeamRun run{open_map(9, 27), cv::Mat1f(9, 27, 0.0f), {{4, 13}}};
  run.priority(cv::Rect(3, 3, 3, 3)).setTo(0.5f);
  run.priority(cv::Rect(21, 3, 3, 3)).setTo(0.5f);
  PlannerPolicy planner;
  EXPECT_EQ(run.actions({&planner})[0], Action::W);
}

TEST(PlannerPolicy, StandingOnItsTargetItMovesWhereTheFootprintCleansMost) {
  // A 0.5 patch around (4,4) and 0.9 at (4,6). Footprint sums: 4.5 at (4,4), the target, where
  // the robot stands; of its neighbours E (4,5) holds 6 x 0.5 + 0.9 = 3.9, NE and SE 2 + 0.9,
  // N, S and W 3.0 each. Cleaning happens where a move ends, so: E.
  TeamRun run{open_map(9, 9), cv::Mat1f(9, 9, 0.0f), {{4, 4}}};
  run.priority(cv::Rect(3, 3, 3, 3)).setTo(0.5f);
  run.priority(4, 6) = 0.9f;
  PlannerPolicy planner;
  EXPECT_EQ(run.actions({&planner})[0], Action::E);
}

TEST(PlannerPolicy, WhenEveryHotBlockIsClaimedTheOthersJoinTheBest) {
  TeamRun run{open_map(9, 27), cv::Mat1f(9, 27, 0.0f), {{4, 13}, {4, 26}}};
  run.priority(cv::Rect(3, 3, 3, 3)).setTo(0.5f);
  PlannerPolicy p0, p1;
  const std::vector<Action> a = run.actions({&p0, &p1});
  EXPECT_EQ(a[0], Action::W);
  EXPECT_EQ(a[1], Action::W);  // rather than wandering off
}

TEST(PlannerPolicy, WalksAroundAWallAlongAShortestPath) {
  // One 9 x 9 block; the wall in column 4 leaves rows 7 and 8 open. The only priority is at (1,7),
  // so the target is (1,7) itself (of the 9 cells whose footprint holds it, the dirtiest).
  // Shortest path from (1,1): 6 steps to the gap at (7,4), 6 from there; the footprint reaches
  // (1,7) one step before the end, after 11 moves. Crossing at (8,4) would take 14.
  TeamRun run{drawn_map({"....#....",
                         "....#....",
                         "....#....",
                         "....#....",
                         "....#....",
                         "....#....",
                         "....#....",
                         ".........",
                         "........."}),
              cv::Mat1f(9, 9, 0.0f), {{1, 1}}};
  run.priority(1, 7) = 1.0f;
  PlannerPolicy planner;
  planner.reset(3);
  while (run.priority(1, 7) > 0.0f && run.steps < 30) run.step({&planner});
  EXPECT_EQ(run.steps, 11);
}

TEST(PlannerPolicy, OnACleanStationItKeepsMoving) {
  TeamRun run{drawn_map({"..........",
                         "..####....",
                         "..#.......",
                         "..#...##..",
                         "......#...",
                         ".........."}),
              cv::Mat1f(6, 10, 0.0f), {{0, 0}, {5, 9}}};
  PlannerPolicy p0, p1;
  p0.reset(4);
  p1.reset(5);
  for (int t = 0; t < 200; ++t) {
    const std::vector<Cell> before = run.robots;
    run.step({&p0, &p1});
    EXPECT_FALSE(run.robots[0] == before[0]) << "step " << t;
    EXPECT_FALSE(run.robots[1] == before[1]) << "step " << t;
  }
}

TEST(PlannerPolicy, TheSameObservationGivesTheSameActionWhateverTheSeed) {
  const auto map = drawn_map({"....................",
                              "....................",
                              "....######..........",
                              "....#...............",
                              "....#.......####....",
                              "............#.......",
                              "....................",
                              "...................."});
  cv::Mat1f s(8, 20, 0.0f);
  base::Rng fill(7);
  for (int r = 0; r < 8; ++r)
    for (int c = 0; c < 20; ++c)
      if (map->free(r, c) && fill.bernoulli(0.2)) s(r, c) = static_cast<float>(fill.uniform01());
  const std::vector<Cell> team{{0, 0}, {7, 19}, {3, 6}, {6, 10}};
  for (int i = 0; i < 4; ++i) {
    PlannerPolicy a, b;
    a.reset(100);
    b.reset(200);
    const Observation obs{s, *map, team[i], 1, 0, i, team};
    const Action first = a.act(obs);
    EXPECT_EQ(b.act(obs), first) << "robot " << i;
    EXPECT_EQ(a.act(obs), first) << "robot " << i;  // no hidden state while there is priority
  }
  // Without a published team, a robot plans as if it were alone: as robot 0 of a team of one.
  PlannerPolicy alone, solo;
  const std::vector<Cell> just_me{team[2]};
  EXPECT_EQ(alone.act({s, *map, team[2], 1, 0}), solo.act({s, *map, team[2], 1, 0, 0, just_me}));
}

// ---- sweep -----------------------------------------------------------------------------------

TEST(SweepStrips, SplitTheFreeCellsEvenlyByColumns) {
  // Free cells per column: 4 4 2 4 3 3 2 (22 in all); running totals 0 4 8 10 14 17 20 22.
  const auto map = drawn_map({"..#....",
                              "..#....",
                              "......#",
                              "....###"});
  auto free_in = [&](ColumnRange s) { return cv::countNonZero(map->free.colRange(s.begin, s.end)); };
  const auto one = split_into_strips(*map, 1);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0], (ColumnRange{0, 7}));
  // k = 2: half is 11; the running total is nearest at 10 (after column 2).
  const auto two = split_into_strips(*map, 2);
  ASSERT_EQ(two.size(), 2u);
  EXPECT_EQ(two[0], (ColumnRange{0, 3}));
  EXPECT_EQ(two[1], (ColumnRange{3, 7}));
  EXPECT_EQ(free_in(two[0]), 10);
  EXPECT_EQ(free_in(two[1]), 12);
  // k = 3: thirds at 7.33 and 14.67; nearest running totals 8 (after column 1) and 14 (after 3).
  const auto three = split_into_strips(*map, 3);
  ASSERT_EQ(three.size(), 3u);
  EXPECT_EQ(three[0], (ColumnRange{0, 2}));
  EXPECT_EQ(three[1], (ColumnRange{2, 4}));
  EXPECT_EQ(three[2], (ColumnRange{4, 7}));
  EXPECT_EQ(free_in(three[0]), 8);
  EXPECT_EQ(free_in(three[1]), 6);
  EXPECT_EQ(free_in(three[2]), 8);
}

TEST(SweepStrips, AnEvenSplitFallingBetweenTwoColumnsGoesToTheEarlier) {
  // Free cells per column 1 2 1: half is 2, running totals 1 (after column 0) and 3 (after 1)
  // are equally near.
  const auto map = drawn_map({"...", "#.#"});
  const auto s = split_into_strips(*map, 2);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0], (ColumnRange{0, 1}));
  EXPECT_EQ(s[1], (ColumnRange{1, 3}));
}

TEST(SweepStrips, EveryStripGetsAColumnWhenThereAreEnough) {
  // All free cells in column 0: by counts alone strips 1 and 2 would be empty.
  const auto map = drawn_map({"....", ".###", ".###"});
  const auto s = split_into_strips(*map, 3);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0], (ColumnRange{0, 1}));
  EXPECT_EQ(s[1], (ColumnRange{1, 2}));
  EXPECT_EQ(s[2], (ColumnRange{2, 4}));
}

TEST(SweepWaypoints, LanesAreCentredRowsAndAlternateDirection) {
  // 10 rows, footprint 3: 4 lanes cover 12 rows, 2 too many, split 1 above and 1 below, so the
  // lanes are rows 0, 3, 6 and 9. Columns 1..3 of strip [0, 5) keep the footprints inside it.
  const auto map = drawn_map({".....", ".....", ".....", "..#..", ".....",
                              ".....", ".....", ".....", ".....", "....."});
  const std::vector<Cell> expected{{0, 1}, {0, 2}, {0, 3}, {3, 3}, {3, 1},  // (3,2) is a wall
                                   {6, 1}, {6, 2}, {6, 3}, {9, 3}, {9, 2}, {9, 1}};
  EXPECT_EQ(sweep_waypoints(*map, {0, 5}, 1), expected);
  // A strip narrower than a footprint (columns 3-4) is swept along its middle column, 3.
  const std::vector<Cell> middle{{0, 3}, {3, 3}, {6, 3}, {9, 3}};
  EXPECT_EQ(sweep_waypoints(*map, {3, 5}, 1), middle);
}

TEST(SweepPolicy, ALoneRobotCoversAnOpenStationInTheHandCountedSteps) {
  // 9 x 12, footprint 3 x 3: lanes at rows 1, 4, 7, columns 1..10. From (0,0): 1 step to (1,1),
  // 9 along lane 1, 3 down, 9 back, 3 down, 9 along: the last column is covered at step 34.
  TeamRun run{open_map(9, 12), cv::Mat1f(9, 12, 0.0f), {{0, 0}}};
  cv::Mat1b covered(9, 12, static_cast<unsigned char>(0));
  SweepPolicy sweep;
  sweep.reset(1);
  for (int t = 1; t <= 34; ++t) {
    for (const cv::Rect& f : run.step({&sweep})) covered(f).setTo(1);
    if (t == 33) {
      EXPECT_LT(cv::countNonZero(covered), 9 * 12);
    }
  }
  EXPECT_EQ(cv::countNonZero(covered), 9 * 12);
  EXPECT_EQ(run.robots[0], (Cell{7, 10}));
  // Then it starts again: (1,1) is 9 steps away.
  for (int t = 0; t < 9; ++t) run.step({&sweep});
  EXPECT_EQ(run.robots[0], (Cell{1, 1}));
}

TEST(SweepPolicy, SkipsWaypointsItCannotReach) {
  // Lane 2 (row 4) runs through a walled pocket: (4,5) and (4,6) cannot be reached, (4,4) and
  // (4,7) are walls. Hand count: 1 + 9 along row 1, 3 down, 2 to (4,8), 7 around the pocket over
  // row 2 to (4,3), 2 to (4,1), 3 down, 9 along row 7: at (7,10) after 36 steps.
  TeamRun run{drawn_map({"............",
                         "............",
                         "............",
                         "....####....",
                         "....#..#....",
                         "....####....",
                         "............",
                         "............",
                         "............"}),
              cv::Mat1f(9, 12, 0.0f), {{0, 0}}};
  SweepPolicy sweep;
  sweep.reset(1);
  while (!(run.robots[0] == Cell{7, 10}) && run.steps < 80) run.step({&sweep});
  EXPECT_EQ(run.steps, 36);
}

TEST(SweepPolicy, EachRobotCleansOnlyItsOwnStripOnceThere) {
  // 9 x 12 open: every column holds 9 free cells, so 2 strips are columns 0-5 and 6-11, with lanes
  // in columns 1-4 and 7-10. Both start in the bottom-left corner; robot 1 first crosses strip 0.
  TeamRun run{open_map(9, 12), cv::Mat1f(9, 12, 0.0f), {{8, 0}, {8, 1}}};
  const auto strips = split_into_strips(*run.map, 2);
  ASSERT_EQ(strips[0], (ColumnRange{0, 6}));
  ASSERT_EQ(strips[1], (ColumnRange{6, 12}));
  const Cell first_waypoint[2] = {{1, 1}, {1, 7}};
  bool arrived[2] = {false, false};
  cv::Mat1b covered(9, 12, static_cast<unsigned char>(0));
  SweepPolicy s0, s1;
  s0.reset(1);
  s1.reset(2);
  for (int t = 0; t < 150; ++t) {
    const std::vector<cv::Rect> cleaned = run.step({&s0, &s1});
    for (int i = 0; i < 2; ++i) {
      if (!arrived[i]) {
        arrived[i] = run.robots[i] == first_waypoint[i];
        continue;
      }
      covered(cleaned[i]).setTo(1);
      EXPECT_GE(cleaned[i].x, strips[i].begin) << "robot " << i << " step " << t;
      EXPECT_LE(cleaned[i].x + cleaned[i].width, strips[i].end) << "robot " << i << " step " << t;
    }
  }
  EXPECT_TRUE(arrived[0] && arrived[1]);
  EXPECT_EQ(cv::countNonZero(covered), 9 * 12);  // together, once there, they cover everything
}

// ---- lookahead ---------------------------------------------------------------------------------

// A corridor one cell high (walls above and below: only E and W move), a single-cell footprint, the
// robot at column 5 and priorities set by hand (sums exact in binary). Depth 3 throughout.
struct Corridor {
  std::shared_ptr<const sim::StationMap> map = drawn_map({"###########", "...........", "###########"});
  cv::Mat1f priority = cv::Mat1f(3, 11, 0.0f);
  Observation at_five() const { return {priority, *map, {1, 5}, 0, 0}; }
  Action lookahead(std::uint64_t seed) const {
    LookaheadPolicy p;
    p.reset(seed);
    return p.act(at_five());
  }
};

TEST(Lookahead, TakesTheRowWorthMoreCellsForTheSamePriorityWhereGreedyTakesTheNearestPeak) {
  // 0.5 next door east; 0.25 in each of the three cells west. Every three-move sequence, by hand:
  // W W W cleans 0.75 in 3 dirty cells; W E E 0.25 + 0.5 (2 cells); E W W 0.5 + 0.25 (2 cells);
  // E E E 0.5; a blocked first move (stay) at most 0.5. So: west. Counting the east cell again on
  // a way back (E W E: 1.0) would send it east.
  Corridor c;
  c.priority(1, 6) = 0.5f;
  for (int col : {4, 3, 2}) c.priority(1, col) = 0.25f;
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    GreedyPolicy greedy;
    greedy.reset(seed);
    EXPECT_EQ(greedy.act(c.at_five()), Action::E) << "seed " << seed;
    EXPECT_EQ(c.lookahead(seed), Action::W) << "seed " << seed;
  }
}

TEST(Lookahead, PutsPriorityBeforeTheCountOfDirtyCells) {
  // 0.5 in each of the two cells east (E E: 1.0 in 2 cells) against 0.25 in each of the three west
  // (W W W: 0.75 in 3). More priority wins, though west has more dirty cells.
  Corridor c;
  for (int col : {6, 7}) c.priority(1, col) = 0.5f;
  for (int col : {4, 3, 2}) c.priority(1, col) = 0.25f;
  for (std::uint64_t seed : {1u, 2u, 3u}) EXPECT_EQ(c.lookahead(seed), Action::E) << "seed " << seed;
}

TEST(Lookahead, EachFirstMoveIsSearchedOnTheMapAsObservedNotAsAnEarlierMoveLeftIt) {
  // Open station, single-cell footprint at (5, 5); 0.25 at (5,4), (6,4) and (7,4). Only W S S
  // cleans all three (0.75): no other first move reaches three of them in three moves. SW is
  // searched before W and cleans (6,4) first; had its cleaning been left in the copy, W would find
  // 0.5 and tie with SW.
  auto map = open_map(11, 11);
  cv::Mat1f priority(11, 11, 0.0f);
  for (int r : {5, 6, 7}) priority(r, 4) = 0.25f;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    LookaheadPolicy p;
    p.reset(seed);
    EXPECT_EQ(p.act({priority, *map, {5, 5}, 0, 0}), Action::W) << "seed " << seed;
  }
}

TEST(Lookahead, SeesPastAnEmptyCellWhereGreedySeesNothing) {
  // 0.5 two cells east, 0.25 two cells west, nothing next door: greedy's footprint scores tie at 0
  // (and its views, which take in the whole corridor), so it goes either way at random; the lookahead
  // finds E E (0.5) better than W W (0.25) on every seed.
  Corridor c;
  c.priority(1, 7) = 0.5f;
  c.priority(1, 3) = 0.25f;
  int greedy_east = 0;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    EXPECT_EQ(c.lookahead(seed), Action::E) << "seed " << seed;
    GreedyPolicy greedy;
    greedy.reset(seed);
    const Action a = greedy.act(c.at_five());
    EXPECT_TRUE(a == Action::E || a == Action::W);
    greedy_east += a == Action::E ? 1 : 0;
  }
  EXPECT_GT(greedy_east, 5);  // both ways, by its random tie-break
  EXPECT_LT(greedy_east, 35);
}

TEST(PolicyRegistry, ListsThePlannersAfterTheFirstBaselinesAndNamesThemInErrors) {
  EXPECT_EQ(policy_names(), (std::vector<std::string>{"random", "greedy", "planner", "sweep", "lookahead"}));
  EXPECT_EQ(make_policy("planner")->name(), "planner");
  EXPECT_EQ(make_policy("sweep")->name(), "sweep");
  try {
    make_policy("sweeper");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("(available: random, greedy, planner, sweep, lookahead)"), std::string::npos)
        << e.what();
  }
}

// ---- the default station ---------------------------------------------------------------------

// Behaviour on the real map, with the time one act takes printed (timing goals belong in
// benchmarks, so it is not asserted).
TEST(DefaultStation, EightPlannersAndSweepersCleanTheTermini) {
  const auto map = std::make_shared<const sim::StationMap>(
      mapio::load_station_map(std::string(RAILSAN_SOURCE_DATA_DIR) + "/maps/termini/termini.yaml"));
  const int robots = 8;
  const int steps = 60;
  for (const char* name : {"planner", "sweep"}) {
    sim::Episode episode(map, sim::SimConfig{}, robots, 1);
    std::vector<std::unique_ptr<Policy>> team;
    for (int k = 0; k < robots; ++k) {
      team.push_back(make_policy(name));
      team.back()->reset(static_cast<std::uint64_t>(k));
    }
    std::vector<double> cleaned(robots, 0.0);
    std::vector<double> seconds(robots, 0.0);
    for (int t = 0; t < steps; ++t) {
      std::vector<Action> actions;
      for (int k = 0; k < robots; ++k) {
        const auto start = std::chrono::steady_clock::now();
        actions.push_back(team[k]->act({episode.priority(), episode.map(), episode.robots()[k],
                                        episode.config().cleaning.footprint_radius_cells, episode.steps_taken(), k,
                                        episode.robots()}));
        seconds[k] += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      }
      const sim::StepOutcome out = episode.step(actions);
      for (int k = 0; k < robots; ++k) cleaned[k] += out.robots[k].cp;
    }
    double total = 0.0;
    for (int k = 0; k < robots; ++k) {
      EXPECT_GT(cleaned[k], 0.0) << name << " robot " << k << " cleaned nothing in " << steps << " steps";
      total += seconds[k];
    }
    std::printf("[ timing ] %s on %dx%d, %d robots: %.1f us per act on average, %.1f us for robot %d\n", name,
                map->rows(), map->cols(), robots, 1e6 * total / (robots * steps), 1e6 * seconds[robots - 1] / steps,
                robots - 1);
  }
}

}  // namespace
}  // namespace railsan::policy
