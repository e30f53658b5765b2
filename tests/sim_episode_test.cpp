// Episode composition: the overlap rule, termination, determinism, the crowd, bad input.
#include <cmath>
#include <cstring>

#include <gtest/gtest.h>

#include "mapio/map_loader.h"
#include "sim/episode.h"
#include "sim_test_support.h"

namespace railsan::sim {
namespace {
using base::Rng;
using test::drawn_map;
using test::open_map;

// No clusters and no spreading: only what the test puts on the map.
SimConfig still_world() {
  SimConfig c;
  c.clusters.probability = 0.0;
  c.spreading.period_steps = 0;
  return c;
}

// Issue 16 item 13: "2 robots do not fit on 1 free cells".
TEST(StartCells, TooManyRobotsAreRefusedWithTheNumberOfFreeCells) {
  const auto one = drawn_map({"#.#"});
  const auto two = drawn_map({"..#"});
  Rng rng(1);
  for (const auto& [map, text] : {std::pair{one, "2 robots do not fit on 1 free cell"}, std::pair{two, "3 robots do not fit on 2 free cells"}}) {
    try {
      random_start_cells(*map, static_cast<int>(map->free_cells()) + 1, rng);
      ADD_FAILURE() << "accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_STREQ(e.what(), text);
    }
  }
}

TEST(OverlapRule, ACellUnderTwoFootprintsCountsOnceForTheLowerId) {
  const auto map = open_map(3, 7);
  Episode ep(map, still_world(), std::vector<Cell>{{1, 1}, {1, 3}}, 1);
  ep.restore_priority(cv::Mat1f(3, 7, 0.5f));
  const std::vector<Action> east{Action::E, Action::E};
  const StepOutcome out = ep.step(east);
  // Robot 0 at (1,2) cleans columns 1..3 (9 cells x 0.5); robot 1 at (1,4) cleans columns 3..5 but
  // column 3 is already clean: 6 cells x 0.5.
  EXPECT_EQ(out.robots[0].position, (Cell{1, 2}));
  EXPECT_EQ(out.robots[1].position, (Cell{1, 4}));
  EXPECT_DOUBLE_EQ(out.robots[0].cp, 4.5);
  EXPECT_DOUBLE_EQ(out.robots[1].cp, 3.0);
  EXPECT_DOUBLE_EQ(out.robots[0].reward, 4.5);
  // Columns 0 and 6 remain: 6 cells x 0.5 = 3, and nothing was counted twice (10.5 - 7.5).
  EXPECT_NEAR(out.metrics.priority_left, 3.0, 1e-6);
}

TEST(OverlapRule, TwoRobotsOnOneCellTheHigherIdGetsThePenalty) {
  const auto map = open_map(3, 5);
  Episode ep(map, still_world(), std::vector<Cell>{{1, 1}, {1, 3}}, 1);
  ep.restore_priority(cv::Mat1f(3, 5, 0.25f));
  const std::vector<Action> meet{Action::E, Action::W};
  const StepOutcome out = ep.step(meet);
  EXPECT_EQ(out.robots[0].position, (Cell{1, 2}));
  EXPECT_EQ(out.robots[1].position, (Cell{1, 2}));
  EXPECT_DOUBLE_EQ(out.robots[0].cp, 9 * 0.25);
  EXPECT_DOUBLE_EQ(out.robots[1].cp, 0.0);
  EXPECT_DOUBLE_EQ(out.robots[1].reward, -2.0);
}

TEST(CollisionRule, ABlockedRobotStaysAndIsPenalisedForCleaningNothingNew) {
  const auto map = drawn_map({".#.",
                              "...",
                              "..."});
  Episode ep(map, still_world(), std::vector<Cell>{{0, 0}}, 1);
  cv::Mat1f s(3, 3, 0.0f);
  s(2, 2) = 0.7f;  // outside robot 0's 3x3 footprint at (0,0)? No: it covers rows 0..1, cols 0..1
  ep.restore_priority(s);
  const std::vector<Action> into_wall{Action::E};
  StepOutcome out = ep.step(into_wall);
  EXPECT_FALSE(out.robots[0].moved);
  EXPECT_EQ(out.robots[0].position, (Cell{0, 0}));
  EXPECT_DOUBLE_EQ(out.robots[0].reward, -2.0);
  const std::vector<Action> off_map{Action::N};
  out = ep.step(off_map);
  EXPECT_FALSE(out.robots[0].moved);
  EXPECT_FLOAT_EQ(ep.priority()(2, 2), 0.7f);
}

TEST(IdleRule, ARobotWithoutAnActionStaysAndDoesNotClean) {
  const auto map = open_map(3, 7);
  Episode ep(map, still_world(), std::vector<Cell>{{1, 1}, {1, 5}}, 1);
  ep.restore_priority(cv::Mat1f(3, 7, 0.5f));
  const std::vector<std::optional<Action>> only_first{Action::E, std::nullopt};
  const StepOutcome out = ep.step(only_first);
  EXPECT_TRUE(out.robots[0].acted);
  EXPECT_DOUBLE_EQ(out.robots[0].cp, 4.5);
  EXPECT_FALSE(out.robots[1].acted);
  EXPECT_FALSE(out.robots[1].moved);
  EXPECT_EQ(out.robots[1].position, (Cell{1, 5}));
  EXPECT_DOUBLE_EQ(out.robots[1].cp, 0.0);
  EXPECT_DOUBLE_EQ(out.robots[1].reward, 0.0);  // no action, no transition: neither reward nor penalty
  EXPECT_FLOAT_EQ(ep.priority()(1, 5), 0.5f);   // its footprint was not cleaned
}

TEST(Termination, EndsWhenTheGoalFractionIsClean) {
  // 50 free cells, two dirty: 48/50 = 96% clean. Cleaning one makes 49/50 = 98%: the goal.
  const auto map = open_map(1, 50);
  SimConfig c = still_world();
  c.cleaning.footprint_radius_cells = 0;
  Episode ep(map, c, std::vector<Cell>{{0, 9}}, 1);
  cv::Mat1f s(1, 50, 0.0f);
  s(0, 10) = 1.0f;
  s(0, 11) = 1.0f;
  ep.restore_priority(s);
  EXPECT_DOUBLE_EQ(ep.metrics().clean_fraction, 0.96);
  EXPECT_FALSE(ep.done());
  const std::vector<Action> east{Action::E};
  const StepOutcome out = ep.step(east);
  EXPECT_DOUBLE_EQ(out.metrics.clean_fraction, 0.98);
  EXPECT_TRUE(out.done);
  EXPECT_TRUE(out.reached_goal);
  EXPECT_EQ(out.step, 1);
  EXPECT_THROW(ep.step(east), std::logic_error);
}

TEST(Termination, EndsAfterMaxStepsWithoutTheGoal) {
  const auto map = open_map(5, 5);
  SimConfig c = still_world();
  ASSERT_EQ(c.episode.max_steps, 400);
  Episode ep(map, c, std::vector<Cell>{{0, 0}}, 1);
  cv::Mat1f s(5, 5, 0.0f);
  s(4, 4) = 1.0f;  // 24/25 = 96% clean, never reached by a robot that keeps hitting the wall
  ep.restore_priority(s);
  const std::vector<Action> north{Action::N};
  StepOutcome out;
  for (int i = 0; i < 399; ++i) {
    out = ep.step(north);
    ASSERT_FALSE(out.done) << "step " << out.step;
  }
  out = ep.step(north);
  EXPECT_EQ(out.step, 400);
  EXPECT_TRUE(out.done);
  EXPECT_FALSE(out.reached_goal);
  EXPECT_THROW(ep.step(north), std::logic_error);
}

TEST(Termination, ACleanMapIsDoneBeforeTheFirstStep) {
  Episode ep(open_map(4, 4), still_world(), 2, 7);
  EXPECT_TRUE(ep.done());
  EXPECT_TRUE(ep.reached_goal());
  EXPECT_EQ(ep.steps_taken(), 0);
}

TEST(Spreading, HappensEveryPsiSteps) {
  const auto map = open_map(9, 9);
  SimConfig c = still_world();
  c.spreading.period_steps = 3;
  c.episode.goal_clean_fraction = 1.0;
  Episode ep(map, c, std::vector<Cell>{{0, 0}}, 1);
  cv::Mat1f s(9, 9, 0.0f);
  s(5, 5) = 1.0f;
  ep.restore_priority(s);
  const std::vector<Action> north{Action::N};
  ep.step(north);
  ep.step(north);
  EXPECT_FLOAT_EQ(ep.priority()(5, 5), 1.0f);  // steps 1 and 2: no spreading
  ep.step(north);
  const cv::Mat1f k = spreading_kernel(0.9);
  EXPECT_NEAR(ep.priority()(5, 5), k(3, 0) * k(3, 0), 1e-7);  // step 3: one convolution
}

std::shared_ptr<const StationMap> termini() {
  return std::make_shared<const StationMap>(
      mapio::load_station_map(std::string(RAILSAN_SOURCE_DATA_DIR) + "/maps/termini/termini.yaml"));
}

// A fixed pseudo-random action sequence, independent of the episode.
std::vector<Action> scripted_actions(Rng& rng, int robots) {
  std::vector<Action> a(static_cast<std::size_t>(robots));
  for (auto& x : a) x = static_cast<Action>(rng.below(kActionCount));
  return a;
}

bool bit_equal(const cv::Mat1f& a, const cv::Mat1f& b) {
  return a.size() == b.size() && a.isContinuous() && b.isContinuous() &&
         std::memcmp(a.data, b.data, a.total() * sizeof(float)) == 0;
}

TEST(Determinism, SameSeedSameEpisodeBitForBit) {
  const auto map = termini();
  const SimConfig c;
  Episode a(map, c, 4, 42), b(map, c, 4, 42);
  Rng ra(5), rb(5);
  for (int i = 0; i < 150 && !a.done(); ++i) {
    const StepOutcome oa = a.step(scripted_actions(ra, 4));
    const StepOutcome ob = b.step(scripted_actions(rb, 4));
    for (int k = 0; k < 4; ++k) {
      ASSERT_EQ(oa.robots[k].position, ob.robots[k].position);
      ASSERT_EQ(oa.robots[k].reward, ob.robots[k].reward);  // exact, not near
    }
    ASSERT_EQ(oa.metrics.priority_left, ob.metrics.priority_left);
  }
  EXPECT_TRUE(bit_equal(a.priority(), b.priority()));
  EXPECT_GT(a.metrics().priority_left, 0.0);
}

TEST(Determinism, ADifferentSeedGivesADifferentEpisode) {
  const auto map = termini();
  Episode a(map, SimConfig{}, 4, 42), b(map, SimConfig{}, 4, 43);
  EXPECT_FALSE(bit_equal(a.priority(), b.priority()));
  EXPECT_NE(a.robots(), b.robots());
}

TEST(Determinism, ClustersDoNotDependOnTheTeamAndSmallTeamsStartOnAPrefix) {
  const auto map = termini();
  Episode two(map, SimConfig{}, 2, 9), eight(map, SimConfig{}, 8, 9);
  EXPECT_TRUE(bit_equal(two.priority(), eight.priority()));
  EXPECT_EQ(two.robots()[0], eight.robots()[0]);
  EXPECT_EQ(two.robots()[1], eight.robots()[1]);
  for (const Cell& c : eight.robots()) EXPECT_TRUE(map->is_free(c));
}

TEST(Clusters, EachFreeCellStartsOneWithTheConfiguredProbability) {
  // 200 x 200 free cells at p = 0.02: 800 expected, standard deviation 28; allow 4 sigma.
  const auto map = open_map(200, 200);
  SimConfig c;
  Episode ep(map, c, 0, 3);
  const auto n = static_cast<double>(ep.crowd().clusters().size());
  EXPECT_NEAR(n, 800.0, 4 * 28.0);
  // Every cluster's centre holds the peak.
  for (const Cluster& k : ep.crowd().clusters()) ASSERT_FLOAT_EQ(ep.priority()(k.cell.row, k.cell.col), 1.0f);
}

TEST(Clusters, AnExactCountWhenConfigured) {
  SimConfig c;
  c.clusters.count = 123;
  Episode ep(termini(), c, 0, 3);
  EXPECT_EQ(ep.crowd().clusters().size(), 123u);
}

TEST(Clusters, ObstaclesNeverHoldPriority) {
  const auto map = termini();
  Episode ep(map, SimConfig{}, 8, 11);
  Rng rng(1);
  for (int i = 0; i < 50; ++i) ep.step(scripted_actions(rng, 8));
  for (int r = 0; r < map->rows(); ++r)
    for (int c = 0; c < map->cols(); ++c)
      if (!map->free(r, c)) {
        ASSERT_EQ(ep.priority()(r, c), 0.0f) << r << "," << c;
      }
}

TEST(MovingCrowd, ReDepositsAtEveryWifiUpdateWithUpTo30PercentAbsent) {
  const auto map = termini();
  SimConfig c;
  c.clusters.count = 200;
  c.crowd.moving = true;
  c.crowd.deposit_per_person = 0.0;  // the saturating profile: a present cluster's centre holds the peak
  Episode ep(map, c, 0, 21);
  const std::vector<Cell> start = [&] {
    std::vector<Cell> v;
    for (const auto& k : ep.crowd().clusters()) v.push_back(k.cell);
    return v;
  }();
  const std::vector<Action> none;
  for (int update = 1; update <= 4; ++update) {
    for (int i = 0; i < 15; ++i) ep.step(none);
    ASSERT_EQ(ep.steps_taken(), 15 * update);
    EXPECT_GE(ep.crowd().reduction(), 0.0);
    EXPECT_LE(ep.crowd().reduction(), 0.3);
    std::size_t present = 0;
    for (const Cluster& k : ep.crowd().clusters()) {
      ASSERT_TRUE(map->is_free(k.cell));
      if (k.rank < 1.0 - ep.crowd().reduction()) {
        ++present;
        EXPECT_FLOAT_EQ(ep.priority()(k.cell.row, k.cell.col), 1.0f);  // just re-deposited
      }
    }
    EXPECT_EQ(present, ep.crowd().present());
    EXPECT_GE(static_cast<double>(present), 0.6 * 200);  // 30% at most absent, with sampling slack
  }
  std::size_t moved = 0;
  for (std::size_t i = 0; i < start.size(); ++i) moved += !(start[i] == ep.crowd().clusters()[i].cell);
  EXPECT_GT(moved, 150u);  // after 60 steps at speed 0.5 almost every cluster has moved
}

// Heterogeneous teams: a robot's footprint and speed are its own.
TEST(Bodies, AFastRobotMovesSeveralCellsAndCleansAtEveryOne) {
  // Row 1 of an open 3 x 9 map holds 0.1, 0.2, ..., 0.9 (column c: (c + 1) / 10), the rest 0.
  const auto map = open_map(3, 9);
  Episode ep(map, still_world(), std::vector<Cell>{{1, 0}}, std::vector<RobotBody>{{0, 3}}, 1);
  cv::Mat1f s(3, 9, 0.0f);
  for (int c = 0; c < 9; ++c) s(1, c) = static_cast<float>(c + 1) / 10.0f;
  ep.restore_priority(s);
  const std::vector<Action> east{Action::E};
  StepOutcome out = ep.step(east);
  // Speed 3, footprint of one cell: it enters columns 1, 2 and 3 and cleans 0.2 + 0.3 + 0.4.
  EXPECT_EQ(out.robots[0].position, (Cell{1, 3}));
  EXPECT_TRUE(out.robots[0].moved);
  EXPECT_NEAR(out.robots[0].cp, 0.9, 1e-6);
  EXPECT_EQ(out.robots[0].cleaned, cv::Rect(1, 1, 3, 1));
  EXPECT_FLOAT_EQ(ep.priority()(1, 0), 0.1f);  // where it started: not cleaned (it left)
  EXPECT_FLOAT_EQ(ep.priority()(1, 4), 0.5f);
}

TEST(Bodies, AFastRobotStopsAtTheFirstBlockedCell) {
  const auto map = drawn_map({"......",
                              "...#..",
                              "......"});
  Episode ep(map, still_world(), std::vector<Cell>{{1, 0}}, std::vector<RobotBody>{{0, 4}}, 1);
  ep.restore_priority([&] {
    cv::Mat1f s(3, 6, 0.5f);
    s(1, 3) = 0.0f;  // the obstacle
    return s;
  }());
  const std::vector<Action> east{Action::E};
  StepOutcome out = ep.step(east);
  EXPECT_EQ(out.robots[0].position, (Cell{1, 2}));  // columns 1 and 2, then the wall
  EXPECT_NEAR(out.robots[0].cp, 1.0, 1e-6);
  out = ep.step(east);  // blocked at once: it cleans where it stands (already clean): the penalty
  EXPECT_FALSE(out.robots[0].moved);
  EXPECT_DOUBLE_EQ(out.robots[0].reward, -2.0);
}

TEST(Bodies, EachRobotCleansWithItsOwnFootprint) {
  const auto map = open_map(7, 12);
  // Robot 0 (radius 2: 5 x 5) steps W from (3, 3) to (3, 2); robot 1 (radius 0: one cell) steps E
  // from (3, 8) to (3, 9). Their footprints do not meet.
  Episode ep(map, still_world(), std::vector<Cell>{{3, 3}, {3, 8}}, std::vector<RobotBody>{{2, 1}, {0, 1}}, 1);
  ep.restore_priority(cv::Mat1f(7, 12, 0.1f));
  const std::vector<Action> apart{Action::W, Action::E};
  const StepOutcome out = ep.step(apart);
  EXPECT_NEAR(out.robots[0].cp, 25 * 0.1, 1e-5);
  EXPECT_NEAR(out.robots[1].cp, 0.1, 1e-6);
  EXPECT_EQ(ep.footprint_of(0), cv::Rect(0, 1, 5, 5));
  EXPECT_EQ(ep.footprint_of(1), cv::Rect(9, 3, 1, 1));
  EXPECT_NEAR(out.metrics.priority_left, (84 - 26) * 0.1, 1e-4);
}

TEST(Bodies, TheDefaultBodyIsTheConfigsFootprintAndSpeedOne) {
  SimConfig c = still_world();
  c.cleaning.footprint_radius_cells = 2;
  const Episode ep(open_map(5, 5), c, 3, 1);
  for (const RobotBody& b : ep.bodies()) EXPECT_EQ(b, (RobotBody{2, 1}));
  // A team of bodies starts on the same cells as a team of the same size.
  const Episode same(open_map(5, 5), c, std::vector<RobotBody>(3, RobotBody{0, 2}), 1);
  EXPECT_EQ(same.robots(), ep.robots());
}

TEST(BadInput, ABodyOutOfRangeOrOneTooFewIsRefused) {
  const auto map = open_map(5, 5);
  EXPECT_THROW(Episode(map, still_world(), std::vector<RobotBody>{{1, 0}}, 1), std::invalid_argument);
  EXPECT_THROW(Episode(map, still_world(), std::vector<RobotBody>{{11, 1}}, 1), std::invalid_argument);
  EXPECT_THROW(Episode(map, still_world(), std::vector<Cell>{{0, 0}, {1, 1}}, std::vector<RobotBody>{{1, 1}}, 1),
               std::invalid_argument);
  try {
    validate_body({1, 6}, 4);
    FAIL() << "speed 6 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("robot 4: speed 6"), std::string::npos) << e.what();
  }
}

TEST(ObservedClusters, WithZeroPerPersonEachFreeCentreGetsOneClusterProfileAndTheMetricsFollow) {
  const auto map = drawn_map({".......",
                              "...#...",
                              "......."});
  SimConfig c = still_world();
  c.crowd.deposit_per_person = 0.0;  // the group deposit: tests/sim_crowd_test.cpp
  c.clusters.sigma_cells = 1.0;
  c.clusters.radius_cells = 1.0;  // the centre and its 4 neighbours: 1 and exp(-1/2)
  Episode ep(map, c, 0, 1);
  EXPECT_DOUBLE_EQ(ep.metrics().priority_left, 0.0);
  const std::vector<ObservedGroup> centres{{{1, 1}, 9}, {{1, 3}, 1}, {{5, 5}, 1}};  // free, an obstacle, off the map
  EXPECT_EQ(ep.deposit_observed(centres), 1u);
  EXPECT_FLOAT_EQ(ep.priority()(1, 1), 1.0f);
  EXPECT_FLOAT_EQ(ep.priority()(0, 1), static_cast<float>(std::exp(-0.5)));
  EXPECT_FLOAT_EQ(ep.priority()(0, 0), 0.0f);  // d^2 = 2 > radius^2
  EXPECT_NEAR(ep.metrics().priority_left, 1.0 + 4 * std::exp(-0.5), 1e-5);
  EXPECT_EQ(ep.metrics().clean_cells, ep.metrics().free_cells - 5);
}

TEST(BadInput, WrongNumberOfActionsIsRefused) {
  Episode ep(termini(), SimConfig{}, 3, 1);
  const std::vector<Action> two{Action::N, Action::S};
  EXPECT_THROW(ep.step(two), std::invalid_argument);
}

TEST(BadInput, AStartOnAnObstacleIsRefused) {
  const auto map = drawn_map({".#."});
  EXPECT_THROW(Episode(map, still_world(), std::vector<Cell>{{0, 1}}, 1), std::invalid_argument);
  EXPECT_THROW(Episode(map, still_world(), std::vector<Cell>{{0, 5}}, 1), std::invalid_argument);
}

TEST(BadInput, MoreRobotsThanFreeCellsIsRefused) {
  EXPECT_THROW(Episode(drawn_map({".#."}), still_world(), 3, 1), std::invalid_argument);
}

TEST(BadInput, AnInvalidConfigIsRefused) {
  SimConfig c;
  c.spreading.sigma_cells = -1.0;
  EXPECT_THROW(Episode(open_map(3, 3), c, 1, 1), ConfigError);
}

TEST(BadInput, ARestoredHeatmapMustFitTheMap) {
  const auto map = drawn_map({".#."});
  Episode ep(map, still_world(), 1, 1);
  EXPECT_THROW(ep.restore_priority(cv::Mat1f(2, 3, 0.0f)), std::invalid_argument);
  EXPECT_THROW(ep.restore_priority((cv::Mat1f(1, 3) << 0.0f, 0.5f, 0.0f)), std::invalid_argument);  // obstacle
  EXPECT_THROW(ep.restore_priority((cv::Mat1f(1, 3) << 1.5f, 0.0f, 0.0f)), std::invalid_argument);
  EXPECT_THROW(ep.restore_priority((cv::Mat1f(1, 3) << std::nanf(""), 0.0f, 0.0f)), std::invalid_argument);
}

}  // namespace
}  // namespace railsan::sim
