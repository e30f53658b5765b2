// The moving crowd's deposit (case study 2 and the WiFi crowd): a group adds people *
// crowd.deposit_per_person of its profile onto the floor, capped at 1, so contamination accumulates
// over updates; the saturating clusters.* profile stays one key away (deposit_per_person = 0).
// Expectations are worked by hand on tiny maps.
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "sim/episode.h"
#include "sim/rules.h"
#include "sim_test_support.h"

namespace railsan::sim {
namespace {
using test::drawn_map;
using test::open_map;

const float kSide = static_cast<float>(std::exp(-0.5));  // a 4-neighbour's share at sigma = 1

// One cluster that never moves and is never absent, no spreading: only the deposits change the map.
// Its profile: the centre and its 4 neighbours (sigma 1, radius 1).
SimConfig one_still_group(double per_person, int max_people) {
  SimConfig c;
  c.clusters.count = 1;
  c.spreading.period_steps = 0;
  c.crowd.moving = true;
  c.crowd.speed_cells_per_step = 0.0;
  c.crowd.max_reduction = 0.0;
  c.crowd.deposit_per_person = per_person;
  c.crowd.sigma_cells = 1.0;
  c.crowd.radius_cells = 1.0;
  c.crowd.max_people = max_people;
  c.crowd.start_probability = 0.0;  // no starting dirt: only the group's deposits
  return c;
}

void play_idle(Episode& ep, int steps) {
  const std::vector<Action> none;
  for (int i = 0; i < steps; ++i) ep.step(none);
}

TEST(DepositAddingRule, AddsTheScaledProfileCapsAtOneAndSkipsObstacles) {
  const auto map = drawn_map({"...",
                              "..#",
                              "..."});
  const cv::Mat1f stamp = cluster_stamp(1.0, 1.0, 1.0);
  cv::Mat1f s(3, 3, 0.0f);
  s(1, 1) = 0.2f;
  deposit_adding(s, *map, stamp, 0.3, {1, 1});
  EXPECT_FLOAT_EQ(s(1, 1), 0.5f);          // 0.2 + 0.3
  EXPECT_FLOAT_EQ(s(0, 1), 0.3f * kSide);  // 0 + 0.3 e^-1/2
  EXPECT_FLOAT_EQ(s(1, 0), 0.3f * kSide);
  EXPECT_FLOAT_EQ(s(1, 2), 0.0f);  // an obstacle
  EXPECT_FLOAT_EQ(s(0, 0), 0.0f);  // d^2 = 2 > radius^2
  deposit_adding(s, *map, stamp, 0.6, {1, 1});
  EXPECT_FLOAT_EQ(s(1, 1), 1.0f);  // 0.5 + 0.6 is capped
  EXPECT_NEAR(s(0, 1), 0.9f * kSide, 1e-6);
}

TEST(GroupDeposit, OnePersonAddsItsShareAtEveryUpdate) {
  const auto map = open_map(5, 5);
  const SimConfig c = one_still_group(0.1, 1);  // one person: exactly 0.1 at the centre per update
  Episode ep(map, c, 0, 3);
  ASSERT_EQ(ep.crowd().clusters().size(), 1u);
  const Cell k = ep.crowd().clusters()[0].cell;
  EXPECT_EQ(ep.crowd().clusters()[0].people, 1);
  EXPECT_FLOAT_EQ(ep.priority()(k.row, k.col), 0.1f);  // the deposit at step 0
  play_idle(ep, 14);
  EXPECT_FLOAT_EQ(ep.priority()(k.row, k.col), 0.1f);  // no update before step 15
  play_idle(ep, 1);
  EXPECT_FLOAT_EQ(ep.priority()(k.row, k.col), 0.2f);  // accumulated, not reset to one deposit
  play_idle(ep, 30);                                    // updates at steps 30 and 45
  EXPECT_NEAR(ep.priority()(k.row, k.col), 0.4f, 1e-6);
  // The priority left: 4 deposits of 0.1 * (1 + 4 e^-1/2), wherever the cluster stands on 5 x 5
  // (a centre on the edge loses the neighbours off the map).
  const int neighbours = (k.row > 0) + (k.row < 4) + (k.col > 0) + (k.col < 4);
  EXPECT_NEAR(ep.metrics().priority_left, 0.4 * (1.0 + neighbours * std::exp(-0.5)), 1e-5);
}

TEST(GroupDeposit, ABiggerGroupDepositsInProportionAndSaturatesAtOne) {
  const auto map = open_map(5, 5);
  const SimConfig c = one_still_group(0.03, 20);
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    Episode ep(map, c, 0, seed);
    const Cluster& g = ep.crowd().clusters()[0];
    ASSERT_GE(g.people, 1);
    ASSERT_LE(g.people, 20);
    const double once = std::min(1.0, 0.03 * g.people);
    EXPECT_NEAR(ep.priority()(g.cell.row, g.cell.col), once, 1e-6) << g.people << " people";
    play_idle(ep, 15 * 3);
    EXPECT_NEAR(ep.priority()(g.cell.row, g.cell.col), std::min(1.0, 4 * once), 1e-6) << g.people << " people";
  }
}

TEST(GroupDeposit, AMovingCrowdStartsFromTheDayDirtAndItsGroupsAddOnTop) {
  // start_probability 1 on 5 x 5 with a one-cell clusters.* profile of 0.6: every cell starts at 0.6,
  // and the one group of one person (0.1) adds its profile on top at step 0.
  const auto map = open_map(5, 5);
  SimConfig c = one_still_group(0.1, 1);
  c.crowd.start_probability = 1.0;
  c.clusters.peak = 0.6;
  c.clusters.radius_cells = 0.0;
  Episode ep(map, c, 0, 3);
  const Cell g = ep.crowd().clusters()[0].cell;
  EXPECT_FLOAT_EQ(ep.priority()(g.row, g.col), 0.7f);
  const Cell side{g.row == 0 ? 1 : g.row - 1, g.col};
  EXPECT_FLOAT_EQ(ep.priority()(side.row, side.col), 0.6f + 0.1f * kSide);
  const Cell far{g.row < 2 ? 4 : 0, g.col < 2 ? 4 : 0};
  EXPECT_FLOAT_EQ(ep.priority()(far.row, far.col), 0.6f);
  const int neighbours = (g.row > 0) + (g.row < 4) + (g.col > 0) + (g.col < 4);
  EXPECT_NEAR(ep.metrics().priority_left, 25 * 0.6 + 0.1 * (1 + neighbours * std::exp(-0.5)), 1e-4);
  // The starting dirt is deposited once: the next update adds only the group.
  play_idle(ep, 15);
  EXPECT_FLOAT_EQ(ep.priority()(far.row, far.col), 0.6f);
  EXPECT_FLOAT_EQ(ep.priority()(g.row, g.col), 0.8f);
}

TEST(GroupDeposit, ZeroPerPersonKeepsTheSaturatingClusterProfile) {
  const auto map = open_map(5, 5);
  SimConfig c = one_still_group(0.0, 10);
  c.clusters.sigma_cells = 1.0;
  c.clusters.radius_cells = 1.0;
  Episode ep(map, c, 0, 3);
  const Cluster g = ep.crowd().clusters()[0];
  EXPECT_EQ(g.people, 1);  // not drawn: the old model's random stream
  EXPECT_FLOAT_EQ(ep.priority()(g.cell.row, g.cell.col), 1.0f);
  play_idle(ep, 30);
  EXPECT_FLOAT_EQ(ep.priority()(g.cell.row, g.cell.col), 1.0f);  // the larger of the two, not a sum
  EXPECT_FLOAT_EQ(ep.priority()(g.cell.row + (g.cell.row == 0 ? 1 : -1), g.cell.col), kSide);
}

TEST(GroupDeposit, TheSizesAreDrawnAfterTheCellsHeadingsAndRanks) {
  // The same seed gives the same clusters under both models, apart from their sizes.
  SimConfig groups;
  groups.clusters.count = 50;
  groups.crowd.moving = true;
  groups.crowd.deposit_per_person = 0.02;
  groups.crowd.max_people = 7;
  SimConfig saturating = groups;
  saturating.crowd.deposit_per_person = 0.0;
  const auto map = open_map(30, 30);
  const Crowd a(*map, groups, 5), b(*map, saturating, 5);
  ASSERT_EQ(a.clusters().size(), b.clusters().size());
  int sizes_seen = 0;
  std::vector<bool> seen(8, false);
  for (std::size_t i = 0; i < a.clusters().size(); ++i) {
    Cluster k = a.clusters()[i];
    ASSERT_GE(k.people, 1);
    ASSERT_LE(k.people, 7);
    if (!seen[static_cast<std::size_t>(k.people)]) ++sizes_seen;
    seen[static_cast<std::size_t>(k.people)] = true;
    k.people = 1;
    EXPECT_EQ(k, b.clusters()[i]) << "cluster " << i;
  }
  EXPECT_GE(sizes_seen, 5);  // 50 draws of 1..7 miss a size with probability < 0.01
  // A static crowd draws no sizes whatever the key says: case study 1 is the same episode.
  SimConfig still = groups;
  still.crowd.moving = false;
  const Crowd s(*map, still, 5);
  EXPECT_EQ(s.state(), Crowd(*map, SimConfig{saturating.clusters, {}, {}, {}, {}}, 5).state());
}

TEST(ObservedGroups, EachGroupDepositsItsPeopleAndCentresOffTheFloorAreSkipped) {
  const auto map = drawn_map({".......",
                              "...#...",
                              "......."});
  SimConfig c;
  c.clusters.probability = 0.0;
  c.spreading.period_steps = 0;
  c.crowd.deposit_per_person = 0.1;
  c.crowd.sigma_cells = 1.0;
  c.crowd.radius_cells = 1.0;
  Episode ep(map, c, 0, 1);
  const std::vector<ObservedGroup> groups{{{1, 1}, 4}, {{1, 5}, 30}, {{1, 3}, 2}, {{5, 5}, 2}};
  EXPECT_EQ(ep.deposit_observed(groups), 2u);  // an obstacle and a cell off the map are skipped
  EXPECT_FLOAT_EQ(ep.priority()(1, 1), 0.4f);
  EXPECT_FLOAT_EQ(ep.priority()(0, 1), 0.4f * kSide);
  EXPECT_FLOAT_EQ(ep.priority()(1, 5), 1.0f);  // 30 people: capped at 1, and so is its profile
  EXPECT_FLOAT_EQ(ep.priority()(0, 5), kSide);
  EXPECT_FLOAT_EQ(ep.priority()(1, 3), 0.0f);
  // (1, 2) is a neighbour of the first group only; (1, 4) of the second.
  EXPECT_FLOAT_EQ(ep.priority()(1, 2), 0.4f * kSide);
  EXPECT_FLOAT_EQ(ep.priority()(1, 4), kSide);
  EXPECT_NEAR(ep.metrics().priority_left, 0.4 * (1 + 4 * std::exp(-0.5)) + 1 + 4 * std::exp(-0.5), 1e-5);
  ep.deposit_observed(groups);  // a second update adds to the first
  EXPECT_FLOAT_EQ(ep.priority()(1, 1), 0.8f);
}

TEST(CrowdConfigKeys, OutOfRangeValuesAreRefusedByName) {
  SimConfig c;
  c.crowd.deposit_per_person = 1.5;
  c.crowd.max_people = 0;
  c.crowd.sigma_cells = 0.0;
  c.crowd.radius_cells = -1.0;
  const std::vector<std::string> errors = config_errors(c);
  ASSERT_EQ(errors.size(), 4u);
  EXPECT_EQ(errors[0], "crowd.deposit_per_person = 1.5 is outside [0, 1]");
  EXPECT_EQ(errors[1], "crowd.sigma_cells = 0 is outside [0.1, 50]");
  EXPECT_EQ(errors[2], "crowd.radius_cells = -1 is outside [0, 100]");
  EXPECT_EQ(errors[3], "crowd.max_people = 0 is outside [1, 100000]");
  EXPECT_THROW(Episode(open_map(3, 3), c, 0, 1), ConfigError);
}

}  // namespace
}  // namespace railsan::sim
