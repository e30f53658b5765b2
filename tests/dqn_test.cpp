// The DQN pieces: replay, epsilon schedule, encoders, TD targets, and a learner that learns.
#include <array>
#include <cstdlib>
#include <numeric>
#include <optional>
#include <string>

#include <gtest/gtest.h>

#include "dqn/dqn_policy.h"
#include "dqn/learner.h"
#include "sim/actions.h"
#include "protocol/codec.h"
#include "sim_test_support.h"

namespace railsan::dqn {
namespace {

RawObservation obs_of(const cv::Mat1f& priority, sim::Cell cell) {
  return {std::make_shared<const std::vector<std::uint16_t>>(protocol::quantize_priority(priority)), cell};
}

TEST(ReplayBuffer, KeepsTheNewestCapacityTransitionsInOrder) {
  ReplayBuffer replay(3);
  for (int i = 0; i < 5; ++i) {
    Transition t;
    t.action = i;
    replay.add(t);
  }
  ASSERT_EQ(replay.size(), 3u);
  EXPECT_EQ(replay.at(0).action, 2);  // 0 and 1 were replaced
  EXPECT_EQ(replay.at(1).action, 3);
  EXPECT_EQ(replay.at(2).action, 4);
  EXPECT_THROW(replay.at(3), std::out_of_range);
  EXPECT_THROW(ReplayBuffer(0), std::invalid_argument);
}

TEST(ReplayBuffer, SamplesUniformlyAndRepeatablyForASeed) {
  ReplayBuffer replay(4);
  for (int i = 0; i < 4; ++i) {
    Transition t;
    t.action = i;
    replay.add(t);
  }
  base::Rng a(5), b(5);
  std::array<int, 4> counts{};
  for (int k = 0; k < 100; ++k) {
    const auto sa = replay.sample(10, a);
    const auto sb = replay.sample(10, b);
    for (std::size_t i = 0; i < 10; ++i) {
      ASSERT_EQ(sa[i], sb[i]);
      ++counts[static_cast<std::size_t>(sa[i]->action)];
    }
  }
  // 1000 draws over 4 items: each near 250 (sd ~14); allow 5 sd.
  for (int c : counts) EXPECT_NEAR(c, 250, 70);
  EXPECT_THROW(ReplayBuffer(2).sample(1, a), std::invalid_argument);
}

TEST(EpsilonSchedule, DecaysLinearlyThenStays) {
  const EpsilonSchedule e{1.0, 0.1, 100};
  EXPECT_DOUBLE_EQ(e.at(0), 1.0);
  EXPECT_DOUBLE_EQ(e.at(50), 0.55);
  EXPECT_DOUBLE_EQ(e.at(100), 0.1);
  EXPECT_DOUBLE_EQ(e.at(10'000), 0.1);
  EXPECT_DOUBLE_EQ(e.at(-5), 1.0);
}

TEST(FullStateEncoder, IsThePriorityMapAndTheFootprintMask) {
  const auto map = test::open_map(3, 4);
  FullStateEncoder enc(map, 1);
  EXPECT_EQ(enc.shape(), (nn::Shape{2, 3, 4}));
  cv::Mat1f s(3, 4, 0.0f);
  s(0, 0) = 1.0f;
  s(2, 3) = 0.5f;
  std::vector<float> x(24);
  enc.encode(obs_of(s, {0, 3}), x.data());
  EXPECT_FLOAT_EQ(x[0], 1.0f);
  EXPECT_NEAR(x[11], 0.5f, 1e-5);  // (2, 3)
  // Footprint of radius 1 around (0, 3): rows 0..1, cols 2..3.
  const std::vector<float> mask(x.begin() + 12, x.end());
  EXPECT_EQ(mask, (std::vector<float>{0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 0, 0}));
}

TEST(EgocentricEncoder, CentresTheRobotAndShowsTwoScales) {
  const auto map = test::drawn_map({"........",
                                    "........",
                                    "....#...",
                                    "........"});
  EgocentricEncoder enc(map, 1, 2);  // 3 x 3 windows, 2 x 2 blocks
  EXPECT_EQ(enc.shape(), (nn::Shape{4, 3, 3}));
  cv::Mat1f s(4, 8, 0.0f);
  s(1, 3) = 1.0f;
  s(0, 5) = 0.5f;
  std::vector<float> x(36);
  enc.encode(obs_of(s, {1, 3}), x.data());
  EXPECT_FLOAT_EQ(x[4], 1.0f);             // fine priority at the centre = the robot's cell
  EXPECT_FLOAT_EQ(x[9 + 4 + 3 + 1], 0.0f);  // fine free: (2, 4) is the obstacle, below-right of the centre
  EXPECT_FLOAT_EQ(x[9 + 0], 1.0f);         // (0, 2) is free
  // Coarse: the robot's block is (0, 1), at the window's centre; the window shows blocks
  // rows -1..1, cols 0..2. Block (0, 1) averages cells (0..1, 2..3): 1 / 4 = 0.25.
  EXPECT_NEAR(x[18 + 4], 0.25f, 1e-5);
  EXPECT_NEAR(x[18 + 5], 0.125f, 1e-5);    // block (0, 2): (0, 5) = 0.5 over 4 cells
  EXPECT_FLOAT_EQ(x[18 + 0], 0.0f);        // block (-1, 0): outside the map
  EXPECT_FLOAT_EQ(x[27 + 0], 0.0f);        // ...and not free
  EXPECT_NEAR(x[27 + 7], 1.0f, 1e-5);      // block (1, 1): cells (2..3, 2..3) all free
  EXPECT_NEAR(x[27 + 8], 0.75f, 1e-5);     // block (1, 2): the obstacle (2, 4) is one of 4 cells
}

// encode_many does the frame's work once for a run of observations of one frame: what it writes is,
// value for value, encode() of each, for every channel set, with frames alternating and repeating.
TEST(EgocentricEncoder, EncodingManyObservationsIsEncodingEachOne) {
  const auto map = test::drawn_map({"..........",
                                    "...#......",
                                    "..........",
                                    "......#...",
                                    ".........."});
  cv::Mat1f a(5, 10, 0.0f), b(5, 10, 0.0f);
  a(0, 1) = 0.7f;
  a(4, 9) = 0.2f;
  b(2, 5) = 0.9f;
  b(3, 0) = 0.03f;
  const RawObservation fa = obs_of(a, {0, 0}), fb = obs_of(b, {0, 0});
  auto at = [](const RawObservation& frame, sim::Cell cell, std::vector<sim::Cell> mates) {
    return RawObservation{frame.priority_q, cell, std::move(mates)};
  };
  // Two robots of frame a, three of frame b, one of a again: three runs.
  const std::vector<RawObservation> obs{at(fa, {0, 0}, {{4, 9}}), at(fa, {4, 9}, {{0, 0}}),
                                        at(fb, {2, 5}, {{3, 0}, {2, 4}}), at(fb, {3, 0}, {}),
                                        at(fb, {2, 4}, {{2, 5}}), at(fa, {1, 1}, {{0, 0}})};
  for (const auto& enc : {EgocentricEncoder(map, 2, 2), EgocentricEncoder(map, 1, 3, 0.05),
                          EgocentricEncoder(map, 2, 2, 0.05, true), EgocentricEncoder(map, 3, 2, 0.0, true)}) {
    const std::size_t size = enc.shape().size();
    std::vector<float> many(obs.size() * size, -1.0f), each(obs.size() * size, -2.0f);
    enc.encode_many(obs, many.data());
    for (std::size_t k = 0; k < obs.size(); ++k) enc.encode(obs[k], each.data() + k * size);
    EXPECT_EQ(many, each) << enc.shape().channels << " channels";
  }
  // The base class's loop, for an encoder with nothing to share.
  FullStateEncoder full(map, 1);
  std::vector<float> many(2 * full.shape().size()), each(2 * full.shape().size());
  full.encode_many(std::vector<RawObservation>{obs[0], obs[3]}, many.data());
  full.encode(obs[0], each.data());
  full.encode(obs[3], each.data() + full.shape().size());
  EXPECT_EQ(many, each);
  // A frame of the wrong size is refused as encode() refuses it.
  const RawObservation wrong{std::make_shared<const std::vector<std::uint16_t>>(7, 0), {0, 0}, {}};
  std::vector<float> out(EgocentricEncoder(map, 2, 2).shape().size());
  EXPECT_THROW(EgocentricEncoder(map, 2, 2).encode_many(std::vector<RawObservation>{wrong}, out.data()),
               std::invalid_argument);
}

// The global view: the whole station pooled to the window's side (3 x 3 here) by bands of rows and
// columns, worked out by hand. A 4 x 8 station: row bands [0,1) [1,2) [2,4), column bands [0,2)
// [2,5) [5,8).
TEST(EgocentricEncoder, TheGlobalViewPoolsTheWholeStationByBands) {
  EXPECT_EQ(EgocentricEncoder::band(0, 3, 4), (std::pair{0, 1}));
  EXPECT_EQ(EgocentricEncoder::band(2, 3, 4), (std::pair{2, 4}));
  EXPECT_EQ(EgocentricEncoder::band(1, 3, 8), (std::pair{2, 5}));
  EXPECT_EQ(EgocentricEncoder::band(1, 3, 2), (std::pair{0, 1}));  // fewer cells than bands: shared
  const auto map = test::drawn_map({"........",
                                    "........",
                                    "....#...",
                                    "........"});
  cv::Mat1f s(4, 8, 0.0f);
  s(1, 3) = 1.0f;
  s(0, 5) = 0.5f;
  s(3, 7) = 0.25f;
  s(3, 6) = 0.75f;
  EgocentricEncoder plain(map, 1, 2), mean(map, 1, 2, 0.0, false, GlobalView::mean),
      max(map, 1, 2, 0.0, false, GlobalView::max), mates(map, 1, 2, 0.0, true, GlobalView::mean);
  EXPECT_EQ(mean.shape(), (nn::Shape{7, 3, 3}));
  EXPECT_EQ(mates.shape(), (nn::Shape{10, 3, 3}));
  RawObservation obs = obs_of(s, {1, 3});
  obs.mates = {{3, 7}, {3, 6}, {0, 0}};
  std::vector<float> p(36), x(63), y(63), z(90);
  plain.encode(obs, p.data());
  mean.encode(obs, x.data());
  max.encode(obs, y.data());
  mates.encode(obs, z.data());
  EXPECT_EQ(std::vector<float>(x.begin(), x.begin() + 36), p);  // the window's channels as they were
  const std::vector<float> by_mean{0, 0, 0.5f / 3, 0, 1.0f / 3, 0, 0, 0, 1.0f / 6};
  const std::vector<float> by_max{0, 0, 0.5f, 0, 1.0f, 0, 0, 0, 0.75f};
  const std::vector<float> free{1, 1, 1, 1, 1, 1, 1, 5.0f / 6, 1};  // (2, 4) is one of band (2, 1)'s six cells
  const std::vector<float> self{0, 0, 0, 0, 1, 0, 0, 0, 0};        // (1, 3): row band 1, column band 1
  for (int k = 0; k < 9; ++k) {
    EXPECT_NEAR(x[36 + k], by_mean[k], 1e-4) << k;
    EXPECT_NEAR(y[36 + k], by_max[k], 1e-4) << k;
    EXPECT_NEAR(x[45 + k], free[k], 1e-6) << k;
    EXPECT_EQ(x[54 + k], self[k]) << k;
    EXPECT_EQ(y[54 + k], self[k]) << k;
  }
  // With teammates: the window's 6 channels, then the same three global ones, then the mates by band.
  EXPECT_EQ(std::vector<float>(z.begin() + 54, z.begin() + 81), std::vector<float>(x.begin() + 36, x.end()));
  const std::vector<float> mates_by_band{1, 0, 0, 0, 0, 0, 0, 0, 2};
  EXPECT_EQ(std::vector<float>(z.begin() + 81, z.end()), mates_by_band);
  // One network for any station: the input's shape does not depend on the station's size.
  EXPECT_EQ(EgocentricEncoder(test::open_map(100, 172), 10, 4, 0.0, false, GlobalView::mean).shape(),
            EgocentricEncoder(test::open_map(37, 61), 10, 4, 0.0, false, GlobalView::mean).shape());
  // A station smaller than the grid: every cell in a band, the robot's marked once.
  const auto tiny = test::drawn_map({"..", ".."});
  EgocentricEncoder small(tiny, 1, 1, 0.0, false, GlobalView::max);
  cv::Mat1f t(2, 2, 0.0f);
  t(1, 1) = 0.5f;
  std::vector<float> w(small.shape().size());
  small.encode(obs_of(t, {1, 1}), w.data());
  EXPECT_NEAR(w[36 + 8], 0.5f, 1e-4);  // band (2, 2) = cell (1, 1)
  EXPECT_EQ(std::accumulate(w.begin() + 54, w.begin() + 63, 0.0f), 1.0f);
  EXPECT_THROW(global_view_of("median"), std::invalid_argument);
}

// The dirt channels: cells above the threshold (0.05) at the fine scale, and each block's share of
// them at the coarse one, after the four channels of the plain encoder, which stay as they are.
TEST(EgocentricEncoder, DirtChannelsShowWhichCellsAreStillDirty) {
  const auto map = test::drawn_map({"........",
                                    "........",
                                    "....#...",
                                    "........"});
  EgocentricEncoder plain(map, 1, 2), dirt(map, 1, 2, 0.05);
  EXPECT_EQ(dirt.shape(), (nn::Shape{6, 3, 3}));
  cv::Mat1f s(4, 8, 0.0f);
  s(1, 3) = 1.0f;
  s(0, 5) = 0.5f;
  s(0, 2) = 0.06f;  // dirty, though faint
  s(1, 2) = 0.04f;  // clean: at or below the threshold
  std::vector<float> x(54), y(36);
  dirt.encode(obs_of(s, {1, 3}), x.data());
  plain.encode(obs_of(s, {1, 3}), y.data());
  EXPECT_EQ(std::vector<float>(x.begin(), x.begin() + 36), y);
  // Fine dirt, the window rows 0..2, cols 2..4: (0, 2) and (1, 3) only.
  EXPECT_EQ(std::vector<float>(x.begin() + 36, x.begin() + 45), (std::vector<float>{1, 0, 0, 0, 1, 0, 0, 0, 0}));
  // Coarse: block (0, 1) holds (0, 2) and (1, 3) dirty of its 4 cells; its mean priority is
  // (0.06 + 0.04 + 1) / 4, so a block of four cells at 0.04 and one of one cell at 0.16 look alike
  // there and not here. Block (0, 2): (0, 5) alone. Blocks outside the map: 0.
  EXPECT_NEAR(x[45 + 4], 0.5f, 1e-6);
  EXPECT_NEAR(x[45 + 5], 0.25f, 1e-6);
  EXPECT_NEAR(x[45 + 3], 0.0f, 1e-6);  // block (0, 0): nothing dirty
  EXPECT_FLOAT_EQ(x[45 + 0], 0.0f);    // block (-1, 0): outside
  EXPECT_NEAR(x[18 + 4], (0.06f + 0.04f + 1.0f) / 4, 1e-4);  // the plain coarse priority, for contrast
  EXPECT_THROW(EgocentricEncoder(map, 1, 2, 1.0), std::invalid_argument);
  EXPECT_THROW(EgocentricEncoder(map, 1, 2, -0.1), std::invalid_argument);
}

// The teammate channels: after the plain (and dirt) channels, the number of teammates in each cell
// of the fine window and in each block of the coarse one; teammates beyond the window are not seen.
TEST(EgocentricEncoder, TeammateChannelsCountTheOtherRobotsAtEachScale) {
  const auto map = test::open_map(8, 16);
  EgocentricEncoder plain(map, 1, 2), mates(map, 1, 2, 0.0, true), both(map, 1, 2, 0.05, true);
  EXPECT_EQ(mates.shape(), (nn::Shape{6, 3, 3}));
  EXPECT_EQ(both.shape(), (nn::Shape{8, 3, 3}));
  cv::Mat1f s(8, 16, 0.0f);
  s(3, 5) = 0.7f;
  RawObservation o = obs_of(s, {3, 5});
  // The robot at (3, 5): fine window rows 2..4, cols 4..6; its block (1, 2), coarse window blocks
  // rows 0..2, cols 1..3 (cells rows 0..5, cols 2..7).
  o.mates = {{2, 6},    // fine (0, 2); block (1, 3): coarse (1, 2)
             {3, 5},    // on the robot's own cell: fine (1, 1); block (1, 2): coarse (1, 1)
             {2, 6},    // a second one in the same cell: counts 2
             {5, 2},    // beyond the fine window; block (2, 1): coarse (2, 0)
             {7, 15}};  // beyond both: block (3, 7)
  std::vector<float> x(54), y(36), z(72);
  mates.encode(o, x.data());
  plain.encode(o, y.data());
  both.encode(o, z.data());
  EXPECT_EQ(std::vector<float>(x.begin(), x.begin() + 36), y);
  EXPECT_EQ(std::vector<float>(x.begin() + 36, x.begin() + 45), (std::vector<float>{0, 0, 2, 0, 1, 0, 0, 0, 0}));
  EXPECT_EQ(std::vector<float>(x.begin() + 45, x.end()), (std::vector<float>{0, 0, 0, 0, 1, 2, 1, 0, 0}));
  EXPECT_EQ(std::vector<float>(z.begin() + 54, z.end()), std::vector<float>(x.begin() + 36, x.end()));
  o.mates.clear();
  mates.encode(o, x.data());
  EXPECT_EQ(std::vector<float>(x.begin() + 36, x.end()), std::vector<float>(18, 0.0f));  // nobody else: all 0
}

// DqnPolicy with teammate channels hands the learner the others' cells (the team less itself);
// without, nothing: the transitions of every other preset are as before.
TEST(DqnPolicy, HandsTheTeammatesCellsToItsLearnerOnlyWithTeammateChannels) {
  const auto map = test::open_map(12, 12);
  const std::vector<sim::Cell> team{{1, 1}, {4, 7}, {9, 2}};
  cv::Mat1f s(12, 12, 0.5f);
  for (bool with : {true, false}) {
    DqnConfig c = small_preset();
    c.teammates = with;
    DqnPolicy p(c, map, 1, 7);
    p.reset(1);
    for (int step = 0; step < 3; ++step) {
      p.act({s, *map, team[1], 1, step, 1, team, 1});
      p.feedback(-2.0, false);
    }
    ASSERT_EQ(p.learner().replay().size(), 2u);
    const Transition& t = p.learner().replay().at(0);
    EXPECT_EQ(t.state.cell, team[1]);
    EXPECT_EQ(t.state.mates, with ? (std::vector<sim::Cell>{team[0], team[2]}) : std::vector<sim::Cell>{});
    EXPECT_EQ(t.next.mates, t.state.mates);
  }
}

// The count bonus's count, by hand: the footprint (radius 1) around the cell moved to, clipped to
// the map, counts the cells above the threshold in the map before the move.
TEST(CountBonus, CountsTheFootprintCellsThatWereDirty) {
  cv::Mat1f before(4, 5, 0.0f);
  before(0, 0) = 0.9f;   // in the footprint of (1, 1) and of (0, 0)
  before(1, 2) = 0.06f;  // faint, but above 0.05: dirty
  before(2, 2) = 0.04f;  // below the threshold: clean already
  before(3, 4) = 1.0f;   // outside both footprints
  const auto q = protocol::quantize_priority(before);
  EXPECT_EQ(cells_made_clean(q, 4, 5, {1, 1}, 1, 0.05), 2);
  EXPECT_EQ(cells_made_clean(q, 4, 5, {0, 0}, 1, 0.05), 1);   // clipped at the corner
  EXPECT_EQ(cells_made_clean(q, 4, 5, {1, 1}, 0, 0.05), 0);   // a footprint of one cell
  EXPECT_EQ(cells_made_clean(q, 4, 5, {2, 3}, 1, 0.05), 2);   // (1, 2) and (3, 4)
  EXPECT_EQ(cells_made_clean(q, 4, 5, {2, 3}, 1, 0.5), 1);    // a higher threshold: (3, 4) only
  EXPECT_THROW(cells_made_clean(q, 5, 5, {0, 0}, 1, 0.05), std::invalid_argument);
}

// DqnPolicy adds the bonus to the reward its learner learns from, computed on the map before the
// step and the cell after it; the episode's return stays Eq. (2)'s.
TEST(DqnPolicy, AddsTheCountBonusToTheLearnersRewardOnly) {
  const auto map = test::open_map(6, 6);
  cv::Mat1f s(6, 6, 0.0f);
  s(2, 3) = 0.5f;
  s(3, 3) = 0.2f;
  s(5, 5) = 0.9f;
  for (double bonus : {0.0, 0.25}) {
    DqnConfig c = small_preset();
    c.clean_bonus = bonus;
    DqnPolicy p(c, map, 1, 7);
    p.reset(1);
    p.act({s, *map, {2, 2}, 1, 0, 0, {}, 1});
    p.feedback(0.7, false);
    p.act({s, *map, {3, 2}, 1, 1, 0, {}, 1});  // moved to (3, 2): its footprint holds (2, 3) and (3, 3)
    ASSERT_EQ(p.learner().replay().size(), 1u);
    EXPECT_FLOAT_EQ(p.learner().replay().at(0).reward, static_cast<float>(0.7 + bonus * 2));
    EXPECT_DOUBLE_EQ(p.episode_return(), 0.7);
  }
}

// A network whose values are the same for every state: every weight 0, and the last layer's bias
// (one per action) `q`.
void set_constant_values(DqnPolicy& p, const std::array<float, 8>& q) {
  auto params = p.learner().main_network().params();
  for (nn::Param* w : params) {
    w->value.setZero();
    ++w->version;
  }
  nn::Param* last_bias = params.back();
  ASSERT_EQ(last_bias->value.size(), 8);
  for (int a = 0; a < 8; ++a) last_bias->value(0, a) = q[static_cast<std::size_t>(a)];
}

// A greedy (not learning) robot never takes a move that the station blocks: where its network
// values a move onto an obstacle or off the map the most, it takes the best of the moves that
// leave its cell; its values otherwise decide as before. A learning robot's choice is its
// network's; RAILSAN_DQN_BLOCKED_MOVES=1 restores the unguarded greedy choice.
TEST(DqnPolicy, AGreedyRobotTakesTheBestMoveThatTheStationDoesNotBlock) {
  // The robot at (1, 1), an obstacle to its east.
  const auto map = test::drawn_map({"....",
                                    "..#.",
                                    "....",
                                    "...."});
  cv::Mat1f s(4, 4, 0.0f);
  const sim::Cell at{1, 1};
  using A = sim::Action;
  const auto act = [&](DqnPolicy& p) { return p.act({s, *map, at, 1, 0, 0, {}, 1}); };
  // Ranked E (blocked: the obstacle), then NE (free: (0, 2)), then the rest.
  const std::array<float, 8> q{0.1f, 0.8f, 0.9f, 0.2f, 0.3f, 0.4f, 0.5f, 0.6f};
  // The guard's switch, as this test found it (restored at the end): off for the guarded robots.
  const char* found = std::getenv("RAILSAN_DQN_BLOCKED_MOVES");
  const std::optional<std::string> saved = found ? std::optional<std::string>(found) : std::nullopt;
  unsetenv("RAILSAN_DQN_BLOCKED_MOVES");
  DqnPolicy greedy(small_preset(), map, 1, 7, false);
  ASSERT_NO_FATAL_FAILURE(set_constant_values(greedy, q));
  EXPECT_EQ(act(greedy), A::NE);
  // Nothing blocked is preferred: the network's first choice stands.
  std::array<float, 8> q_south = q;
  q_south[4] = 2.0f;
  ASSERT_NO_FATAL_FAILURE(set_constant_values(greedy, q_south));
  EXPECT_EQ(act(greedy), A::S);
  // At the corner (0, 0), N, NE, W, SW and NW leave the map: of E, SE and S, the best is taken.
  const std::array<float, 8> off_map{0.9f, 0.9f, 0.1f, 0.3f, 0.2f, 0.9f, 0.9f, 0.9f};
  ASSERT_NO_FATAL_FAILURE(set_constant_values(greedy, off_map));
  EXPECT_EQ(greedy.act({s, *map, {0, 0}, 1, 0, 0, {}, 1}), A::SE);

  setenv("RAILSAN_DQN_BLOCKED_MOVES", "1", 1);
  DqnPolicy unguarded(small_preset(), map, 1, 7, false);
  if (saved) setenv("RAILSAN_DQN_BLOCKED_MOVES", saved->c_str(), 1);
  else unsetenv("RAILSAN_DQN_BLOCKED_MOVES");
  ASSERT_NO_FATAL_FAILURE(set_constant_values(unguarded, q));
  EXPECT_EQ(act(unguarded), A::E);

  DqnConfig no_exploring = small_preset();
  no_exploring.epsilon = {0.0, 0.0, 1};
  DqnPolicy learning(no_exploring, map, 1, 7, true);
  ASSERT_NO_FATAL_FAILURE(set_constant_values(learning, q));
  EXPECT_EQ(act(learning), A::E);
}

TEST(TdTargets, DqnAndDoubleDqnByHand) {
  nn::Matrix target(2, 3), main(2, 3);
  target << 1.0f, 5.0f, 2.0f,
            4.0f, 0.0f, 3.0f;
  main << 9.0f, 0.0f, 0.0f,   // main prefers action 0 in s'
          0.0f, 0.0f, 9.0f;   // and action 2
  const std::vector<float> r{1.0f, -2.0f};
  // DQN: r + 0.5 * max target = 1 + 2.5, and the second is terminal: -2.
  EXPECT_EQ(td_targets(target, main, r, {false, true}, 0.5, false), (std::vector<float>{3.5f, -2.0f}));
  // Double DQN: r + 0.5 * target(s', argmax main) = 1 + 0.5 * 1, -2 + 0.5 * 3.
  EXPECT_EQ(td_targets(target, main, r, {false, false}, 0.5, true), (std::vector<float>{1.5f, -0.5f}));
}

TEST(Presets, ThePaperNetworkAndTheFastOne) {
  const DqnConfig paper = paper_preset();
  EXPECT_EQ(paper.replay_capacity, 10'000u);
  EXPECT_EQ(paper.batch_size, 32);
  EXPECT_DOUBLE_EQ(paper.gamma, 0.99);
  EXPECT_DOUBLE_EQ(paper.learning_rate, 2.5e-4);
  EXPECT_EQ(paper.train_every, 4);
  EXPECT_EQ(paper.target_sync_every * paper.train_every, 10'000);  // 10^4 environment steps
  base::Rng rng(1);
  nn::Network net = build_network(paper, {2, 100, 172}, rng);
  EXPECT_EQ(net.output_shape(), (nn::Shape{8, 1, 1}));
  // 32*2*64+32 + 64*32*16+64 + 64*64*9+64 + 64*9*18*512+512 + 512*8+8
  EXPECT_EQ(net.parameter_count(), 4128u + 32832u + 36928u + 5308928u + 4104u);
  EXPECT_EQ(preset("fast").encoder, "egocentric");
  EXPECT_THROW(preset("huge"), std::invalid_argument);
}

// A corridor: reward 1 for moving E, -1 otherwise, episodes of one step. The learner must come to
// prefer E from every cell.
TEST(DqnLearner, LearnsTheBetterActionOfAOneStepTask) {
  const auto map = test::open_map(1, 9);
  DqnConfig c = fast_preset();
  c.window_half = 2;
  c.window_scale = 2;
  c.learn_start = 64;
  c.train_every = 1;
  c.target_sync_every = 20;
  c.epsilon = {1.0, 1.0, 1};  // always explore while learning: every action is tried
  DqnLearner learner(c, build_encoder(c, map, 1), 42);
  const cv::Mat1f empty(1, 9, 0.0f);
  base::Rng pick(3);
  for (int i = 0; i < 1500; ++i) {
    const sim::Cell cell{0, static_cast<int>(pick.below(9))};
    const RawObservation o = obs_of(empty, cell);
    const int a = learner.act(o, true);
    Transition t{o, a, a == static_cast<int>(sim::Action::E) ? 1.0f : -1.0f, o, true};
    learner.observe(t);
  }
  EXPECT_GT(learner.train_steps(), 1000);
  for (int col = 0; col < 9; ++col) EXPECT_EQ(learner.act(obs_of(empty, {0, col}), false), static_cast<int>(sim::Action::E)) << col;
  EXPECT_LT(learner.last_loss(), 0.1);
}

TEST(DqnLearner, TheTargetNetworkStartsEqualAndFollowsAtSyncs) {
  const auto map = test::open_map(3, 3);
  DqnConfig c = small_preset();  // the two-convolution design, which a 3 x 3 window fits
  c.window_half = 1;
  c.learn_start = 8;
  c.train_every = 1;
  c.target_sync_every = 5;
  DqnLearner learner(c, build_encoder(c, map, 1), 7);
  const cv::Mat1f s(3, 3, 0.5f);
  const RawObservation o = obs_of(s, {1, 1});
  nn::Matrix x(1, learner.main_network().input_shape().size());
  EgocentricEncoder(map, 1, c.window_scale).encode(o, x.data());
  EXPECT_EQ(learner.main_network().forward(x), learner.target_network().forward(x));
  for (int i = 0; i < 11; ++i) learner.observe({o, i % 8, 1.0f, o, false});  // trains at 8, 9, 10, 11
  EXPECT_EQ(learner.train_steps(), 4);
  EXPECT_NE(learner.main_network().forward(x), learner.target_network().forward(x));  // not yet synced
  learner.observe({o, 0, 1.0f, o, false});  // the 5th training step syncs
  EXPECT_EQ(learner.train_steps(), 5);
  EXPECT_EQ(learner.main_network().forward(x), learner.target_network().forward(x));
}

}  // namespace
}  // namespace railsan::dqn
