// The stronger learners' options: n-step returns, prioritized replay (its sum tree, sampling and
// importance weights), the presets that turn them on, and a learner with all of them that learns.
// Every expectation is worked by hand in the comments.
#include <algorithm>
#include <array>
#include <cmath>

#include <limits>

#include <tuple>

#include <gtest/gtest.h>

#include "dqn/learner.h"
#include "protocol/codec.h"
#include "sim/actions.h"
#include "sim_test_support.h"

namespace railsan::dqn {
namespace {

// Observation k: a marker in the cell's column, so that each transition's s and s' can be told.
RawObservation marked(int k) { return {nullptr, {0, k}}; }

Transition step(int from, float reward, bool done = false) { return {marked(from), from % 8, reward, marked(from + 1), done}; }

void expect_transition(const Transition& t, int state, float reward, int next, bool done, int horizon) {
  EXPECT_EQ(t.state.cell.col, state);
  EXPECT_EQ(t.action, state % 8);
  EXPECT_FLOAT_EQ(t.reward, reward) << "from s" << state;
  EXPECT_EQ(t.next.cell.col, next) << "from s" << state;
  EXPECT_EQ(t.done, done) << "from s" << state;
  EXPECT_EQ(t.horizon, horizon) << "from s" << state;
}

// n = 3, gamma = 0.5, rewards 1, 2, 4, 8 and the goal reached at the fourth step.
TEST(NStepReturns, AnEpisodeEndingAtTheGoalFlushesShorterHorizonsWithoutBootstrap) {
  NStepAccumulator acc(3, 0.5);
  EXPECT_TRUE(acc.push(step(0, 1)).empty());
  EXPECT_TRUE(acc.push(step(1, 2)).empty());
  const auto first = acc.push(step(2, 4));
  ASSERT_EQ(first.size(), 1u);
  expect_transition(first[0], 0, 1 + 0.5f * 2 + 0.25f * 4, 3, false, 3);  // 3, bootstrapped from s3 by 0.125
  EXPECT_EQ(acc.pending(), 2u);
  const auto end = acc.push(step(3, 8, true));
  ASSERT_EQ(end.size(), 3u);
  expect_transition(end[0], 1, 2 + 0.5f * 4 + 0.25f * 8, 4, true, 3);  // 6
  expect_transition(end[1], 2, 4 + 0.5f * 8, 4, true, 2);              // 8
  expect_transition(end[2], 3, 8, 4, true, 1);
  EXPECT_EQ(acc.pending(), 0u);
}

// An episode cut by the step limit after two steps, shorter than n: the limit ends it as the goal
// does (done, as a one-step learner's last transition at a timeout is), so both steps carry the
// rest of the episode's rewards and nothing is bootstrapped. The next episode starts afresh.
TEST(NStepReturns, AnEpisodeCutByTheTimeoutBeforeNStepsIsFlushedTheSameWay) {
  NStepAccumulator acc(3, 0.9);
  EXPECT_TRUE(acc.push(step(0, -1)).empty());
  const auto end = acc.push(step(1, 2, true));
  ASSERT_EQ(end.size(), 2u);
  expect_transition(end[0], 0, -1 + 0.9f * 2, 2, true, 2);  // 0.8
  expect_transition(end[1], 1, 2, 2, true, 1);
  EXPECT_TRUE(acc.push(step(10, 5)).empty());  // nothing of the last episode is left
  EXPECT_TRUE(acc.push(step(11, 5)).empty());
  const auto next = acc.push(step(12, 5));
  ASSERT_EQ(next.size(), 1u);
  expect_transition(next[0], 10, 5 + 4.5f + 4.05f, 13, false, 3);
  acc.clear();  // an episode abandoned without a done step
  EXPECT_EQ(acc.pending(), 0u);
  EXPECT_THROW(NStepAccumulator(0, 0.9), std::invalid_argument);
}

TEST(NStepReturns, OneStepPassesEveryTransitionThroughUnchanged) {
  NStepAccumulator acc(1, 0.5);
  const auto out = acc.push(step(4, 3));
  ASSERT_EQ(out.size(), 1u);
  expect_transition(out[0], 4, 3, 5, false, 1);
}

TEST(NStepReturns, TheLearnerStoresTheFoldedTransitionsAndBootstrapsByGammaToTheHorizon) {
  const auto map = test::open_map(1, 9);
  DqnConfig c = small_preset();
  c.n_step = 2;
  c.gamma = 0.5;
  c.learn_start = 1'000'000;  // store only
  DqnLearner learner(c, build_encoder(c, map, 1), 1);
  learner.observe(step(0, 1));
  EXPECT_EQ(learner.replay().size(), 0u);
  learner.observe(step(1, 2));
  learner.observe(step(2, 4, true));
  ASSERT_EQ(learner.replay().size(), 3u);
  expect_transition(learner.replay().at(0), 0, 1 + 0.5f * 2, 2, false, 2);
  expect_transition(learner.replay().at(1), 1, 2 + 0.5f * 4, 3, true, 2);
  expect_transition(learner.replay().at(2), 2, 4, 3, true, 1);
  EXPECT_EQ(learner.env_steps(), 3);  // steps, not stored transitions, drive the schedules
  // Training due at the first step, when nothing is stored yet, waits for a stored transition.
  DqnConfig eager = c;
  eager.learn_start = 0;
  eager.train_every = 1;
  DqnLearner early(eager, build_encoder(eager, map, 1), 1);
  EXPECT_FALSE(early.observe(step(0, 1)));
  EXPECT_EQ(early.train_steps(), 0);

  // Targets: r + gamma^h * Q_target(s', a*) unless done. Q_target rows' maxima 4 and 2.
  nn::Matrix q(3, 2);
  q << 4.0f, 1.0f,
       0.0f, 2.0f,
       9.0f, 9.0f;
  const auto y = td_targets(q, q, {2.0f, 6.0f, 4.0f}, {false, false, true}, {0.25, 0.5, 0.125}, false);
  EXPECT_EQ(y, (std::vector<float>{2.0f + 1.0f, 6.0f + 1.0f, 4.0f}));
}

TEST(SumTree, TotalsPrefixSearchAndUpdatesByHand) {
  SumTree tree(5);  // not a power of two: three padding leaves
  const std::array<double, 5> leaves{1, 0, 3, 2, 4};
  for (std::size_t i = 0; i < leaves.size(); ++i) tree.set(i, leaves[i]);
  EXPECT_DOUBLE_EQ(tree.total(), 10.0);
  // Running sums 1 | 1 | 4 | 6 | 10: each leaf owns [sum before, sum through).
  EXPECT_EQ(tree.find(0.0), 0u);
  EXPECT_EQ(tree.find(0.999), 0u);
  EXPECT_EQ(tree.find(1.0), 2u);  // the zero leaf 1 owns nothing
  EXPECT_EQ(tree.find(3.999), 2u);
  EXPECT_EQ(tree.find(4.0), 3u);
  EXPECT_EQ(tree.find(5.5), 3u);
  EXPECT_EQ(tree.find(6.0), 4u);
  EXPECT_EQ(tree.find(9.999), 4u);
  EXPECT_EQ(tree.find(10.0), 4u);  // at or past the total: the last positive leaf
  tree.set(4, 0.0);
  tree.set(0, 2.5);
  EXPECT_DOUBLE_EQ(tree.total(), 7.5);  // 2.5 + 0 + 3 + 2 + 0
  EXPECT_EQ(tree.find(7.0), 3u);
  EXPECT_EQ(tree.find(100.0), 3u);
  EXPECT_EQ(tree.find(2.5), 2u);
  EXPECT_DOUBLE_EQ(tree.leaf(2), 3.0);
  EXPECT_THROW(tree.set(1, -1.0), std::invalid_argument);
  EXPECT_THROW(tree.set(5, 1.0), std::out_of_range);
  EXPECT_THROW(SumTree(2).find(0.0), std::invalid_argument);  // nothing to find
}

TEST(ImportanceWeights, ForHandMadePriorities) {
  // Priorities 1, 2, 3, 4 with alpha 1: P = 0.1, 0.2, 0.3, 0.4 over N = 4.
  const std::vector<double> p{0.1, 0.2, 0.3, 0.4};
  // beta 1: (4 P)^-1 = 2.5, 1.25, 0.833, 0.625; over the largest: 1, 1/2, 1/3, 1/4.
  const auto w1 = importance_weights(p, 4, 1.0);
  const std::vector<double> want1{1.0, 0.5, 1.0 / 3, 0.25};
  // beta 0.5: (4 P)^-0.5 / (0.4)^-0.5 = sqrt(0.1 / P): 1, sqrt(1/2), sqrt(1/3), 1/2.
  const auto w5 = importance_weights(p, 4, 0.5);
  const std::vector<double> want5{1.0, std::sqrt(0.5), std::sqrt(1.0 / 3), 0.5};
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(w1[i], want1[i], 1e-12);
    EXPECT_NEAR(w5[i], want5[i], 1e-12);
  }
  // beta 0: no correction at all.
  for (double w : importance_weights(p, 4, 0.0)) EXPECT_DOUBLE_EQ(w, 1.0);
}

ReplayBuffer prioritized_1234(double alpha) {
  ReplayBuffer r(4, alpha);
  for (int i = 0; i < 4; ++i) r.add(step(i, 0));
  for (std::size_t i = 0; i < 4; ++i) r.set_priority(i, static_cast<double>(i + 1));
  return r;
}

TEST(PrioritizedReplay, SamplesInProportionToPriorityToTheAlpha) {
  // alpha 1: P = 0.1, 0.2, 0.3, 0.4. 20 000 single draws: counts near 2000, 4000, 6000, 8000
  // (binomial sd at most 70); allow 5 sd.
  ReplayBuffer r = prioritized_1234(1.0);
  base::Rng rng(3);
  std::array<int, 4> counts{};
  for (int k = 0; k < 20'000; ++k) {
    const auto b = r.sample_prioritized(1, 1.0, rng);
    ++counts[b.slots[0]];
    EXPECT_NEAR(b.probabilities[0], 0.1 * static_cast<double>(b.slots[0] + 1), 1e-12);
  }
  for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(counts[i], 2000 * static_cast<int>(i + 1), 350) << i;
  // alpha 0.5: p^0.5 = 1, 1.414, 1.732, 2 over 6.146: slot 3 has probability 0.3254.
  ReplayBuffer half = prioritized_1234(0.5);
  const double want = 2.0 / (1.0 + std::sqrt(2.0) + std::sqrt(3.0) + 2.0);
  int hits = 0;
  for (int k = 0; k < 20'000; ++k) hits += half.sample_prioritized(1, 1.0, rng).slots[0] == 3 ? 1 : 0;
  EXPECT_NEAR(hits / 20'000.0, want, 0.02);
  // A batch of 4 takes one draw from each quarter of the mass: [0, 2.5) is all slot 0 and 1,
  // [7.5, 10) all slot 3.
  const auto b = r.sample_prioritized(4, 1.0, rng);
  EXPECT_LE(b.slots[0], 1u);
  EXPECT_EQ(b.slots[3], 3u);
  // beta 1: w_i = (N P_i)^-1 / max_j (N P_j)^-1 = min_j P_j / P_i.
  const double smallest = *std::min_element(b.probabilities.begin(), b.probabilities.end());
  for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(b.weights[i], smallest / b.probabilities[i], 1e-12);
}

TEST(PrioritizedReplay, NewTransitionsGetTheLargestPrioritySeenAndBadPrioritiesAreRefused) {
  ReplayBuffer r(3, 0.6);
  EXPECT_TRUE(r.prioritized());
  r.add(step(0, 0));
  EXPECT_DOUBLE_EQ(r.priority(0), 1.0);  // the first gets 1
  r.set_priority(0, 5.0);
  r.add(step(1, 0));
  EXPECT_DOUBLE_EQ(r.priority(1), 5.0);
  r.set_priority(0, 0.5);  // lowering one keeps the largest seen
  r.add(step(2, 0));
  EXPECT_DOUBLE_EQ(r.priority(2), 5.0);
  EXPECT_EQ(r.add(step(3, 0)), 0u);  // full: replaces the oldest slot, at the largest priority
  EXPECT_DOUBLE_EQ(r.priority(0), 5.0);
  EXPECT_THROW(r.set_priority(1, 0.0), std::invalid_argument);
  EXPECT_THROW(r.set_priority(1, std::nan("")), std::invalid_argument);
  EXPECT_THROW(r.set_priority(7, 1.0), std::out_of_range);
  ReplayBuffer uniform(3);
  uniform.add(step(0, 0));
  base::Rng rng(1);
  EXPECT_THROW(uniform.sample_prioritized(1, 1.0, rng), std::logic_error);
  EXPECT_THROW(ReplayBuffer(3, -0.5), std::invalid_argument);
}

TEST(PrioritizedReplay, BetaRisesLinearlyToOne) {
  DqnConfig c;
  c.per_beta_start = 0.4;
  c.per_beta_steps = 100;
  EXPECT_DOUBLE_EQ(c.per_beta(0), 0.4);
  EXPECT_DOUBLE_EQ(c.per_beta(50), 0.7);
  EXPECT_DOUBLE_EQ(c.per_beta(100), 1.0);
  EXPECT_DOUBLE_EQ(c.per_beta(1'000), 1.0);
}

TEST(PrioritizedReplay, ATrainingStepSetsEachSampledPriorityToItsTdErrorPlusEpsilon) {
  // One transition, batch 1, done (y = r): the priority after a step is |r - Q(s, a)| + epsilon,
  // Q(s, a) read from the network before the step.
  const auto map = test::open_map(1, 9);
  DqnConfig c = small_preset();
  c.per_alpha = 0.6;
  c.per_epsilon = 0.01;
  c.batch_size = 1;
  c.learn_start = 1'000'000;
  c.window_half = 2;
  DqnLearner learner(c, build_encoder(c, map, 1), 4);
  const RawObservation o{std::make_shared<const std::vector<std::uint16_t>>(9, 0), {0, 4}};
  learner.observe({o, 3, 2.5f, o, true});
  nn::Matrix x(1, learner.main_network().input_shape().size());
  learner.encoder().encode(o, x.data());
  const double q_before = learner.main_network().forward(x)(0, 3);
  learner.train_step();
  EXPECT_NEAR(learner.replay().priority(0), std::fabs(2.5 - q_before) + 0.01, 1e-5);
}

TEST(Presets, TheAblationVariantsAreFastWithTheirOptions) {
  for (const char* name : {"fast-nstep", "fast-per", "fast-dueling", "fast-plus"}) {
    const auto names = preset_names();
    EXPECT_NE(std::find(names.begin(), names.end(), name), names.end()) << name;
    const DqnConfig c = preset(name);
    EXPECT_EQ(c.preset, name);
    EXPECT_EQ(c.network, "fast");
    EXPECT_EQ(c.encoder, "egocentric");
    EXPECT_DOUBLE_EQ(c.gamma, fast_preset().gamma);
  }
  EXPECT_EQ(preset("fast-nstep").n_step, 3);
  EXPECT_GT(preset("fast-per").per_alpha, 0.0);
  EXPECT_TRUE(preset("fast-dueling").dueling);
  const DqnConfig plus = preset("fast-plus");
  EXPECT_TRUE(plus.n_step == 3 && plus.per_alpha > 0.0 && plus.dueling);
  // The shipped presets keep every option off.
  for (const char* name : {"fast", "paper", "small"}) {
    const DqnConfig c = preset(name);
    EXPECT_TRUE(c.n_step == 1 && c.per_alpha == 0.0 && !c.dueling) << name;
  }
  base::Rng rng(1);
  nn::Network net = build_network(plus, {4, 21, 21}, rng);
  EXPECT_EQ(net.output_shape(), (nn::Shape{8, 1, 1}));
  EXPECT_NE(net.describe().find("Dueling"), std::string::npos);
  // Shared layers as fast's, then two streams of 128: 2 (512*128+128) + 128+1 + 128*8+8.
  base::Rng rng2(1);
  nn::Network plain = build_network(fast_preset(), {4, 21, 21}, rng2);
  const std::size_t head = 2 * (512 * 128 + 128) + 129 + 1032, plain_head = 512 * 128 + 128 + 1032;
  EXPECT_EQ(net.parameter_count() - head, plain.parameter_count() - plain_head);
}

TEST(DqnConfigRanges, AnOptionOutOfRangeIsRefusedNamingIt) {
  const auto map = test::open_map(1, 9);
  auto refused = [&](DqnConfig c, const std::string& field) {
    try {
      DqnLearner(c, build_encoder(c, map, 1), 1);
      ADD_FAILURE() << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  DqnConfig c = small_preset();
  c.n_step = 0;
  refused(c, "n_step");
  c = small_preset();
  c.per_alpha = 1.5;
  refused(c, "per_alpha");
  c = small_preset();
  c.per_epsilon = 0.0;
  refused(c, "per_epsilon");
  c = small_preset();
  c.per_beta_start = -0.1;
  refused(c, "per_beta_start");
  c = small_preset();
  c.dirt_threshold = 1.5;
  refused(c, "dirt threshold");  // the encoder, built first, refuses it
  c = paper_preset();
  c.dirt_threshold = 0.05;
  try {  // the full state has no dirt channels: the learner names the field and the encoder
    DqnLearner(c, build_encoder(c, test::open_map(4, 4), 1), 1);
    ADD_FAILURE() << "dirt channels on the full encoder were taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("dirt_threshold is 0.05 but the encoder is 'full'"), std::string::npos) << e.what();
  }
  c = paper_preset();
  c.teammates = true;
  try {  // nor teammate channels
    DqnLearner(c, build_encoder(c, test::open_map(4, 4), 1), 1);
    ADD_FAILURE() << "teammate channels on the full encoder were taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("teammates is on but the encoder is 'full'"), std::string::npos) << e.what();
  }
}

// The global-view presets: fast's window and network family with 3 (4 with teammates) channels
// more, of one shape on any station; a global view is the egocentric encoder's, mean or max only.
TEST(Presets, TheGlobalViewPresetsAreFastWithTheStationPooledBeside) {
  const auto map = test::open_map(100, 172), other = test::open_map(23, 41);
  const nn::Shape fast = build_encoder(fast_preset(), map, 1)->shape();
  for (const auto& [name, view, mates] : {std::tuple{"fast-global", "mean", false},
                                          std::tuple{"fast-global-max", "max", false},
                                          std::tuple{"fast-global-mates", "mean", true}}) {
    SCOPED_TRACE(name);
    const DqnConfig c = preset(name);
    EXPECT_EQ(c.preset, name);
    EXPECT_EQ(c.global_view, view);
    EXPECT_EQ(c.teammates, mates);
    EXPECT_EQ(c.window_half, fast_preset().window_half);
    const nn::Shape s = build_encoder(c, map, 1)->shape();
    EXPECT_EQ(s, (nn::Shape{fast.channels + (mates ? 6 : 3), fast.rows, fast.cols}));
    EXPECT_EQ(build_encoder(c, other, 1)->shape(), s);
    DqnLearner learner(c, build_encoder(c, map, 1), 1);  // and a learner takes it
  }
  EXPECT_EQ(fast_preset().global_view, "");
  DqnConfig bad = preset("fast-global");
  bad.global_view = "median";
  EXPECT_THROW(build_encoder(bad, map, 1), std::invalid_argument);
  bad = paper_preset();
  bad.global_view = "mean";
  try {
    DqnLearner(bad, build_encoder(bad, test::open_map(4, 4), 1), 1);
    ADD_FAILURE() << "a global view on the full encoder was taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("global_view is 'mean' but the encoder is 'full'"), std::string::npos) << e.what();
  }
}

TEST(Presets, FastCountIsFastWithACountBonus) {
  const DqnConfig c = preset("fast-count");
  EXPECT_EQ(c.preset, "fast-count");
  EXPECT_DOUBLE_EQ(c.clean_bonus, 0.05);
  EXPECT_DOUBLE_EQ(c.clean_bonus_threshold, 0.05);
  EXPECT_DOUBLE_EQ(fast_preset().clean_bonus, 0.0);
  const auto map = test::open_map(30, 30);
  EXPECT_EQ(build_encoder(c, map, 1)->shape(), build_encoder(fast_preset(), map, 1)->shape());
  DqnConfig bad = c;
  bad.clean_bonus = -0.1;
  EXPECT_THROW(DqnLearner(bad, build_encoder(bad, map, 1), 1), std::invalid_argument);
  bad = c;
  bad.clean_bonus = std::numeric_limits<double>::infinity();
  EXPECT_THROW(DqnLearner(bad, build_encoder(bad, map, 1), 1), std::invalid_argument);
  bad = c;
  bad.clean_bonus_threshold = 1.0;
  try {
    DqnLearner(bad, build_encoder(bad, map, 1), 1);
    ADD_FAILURE() << "a threshold of 1 was taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("clean_bonus_threshold is 1; it must be in [0, 1)"), std::string::npos) << e.what();
  }
}

TEST(Presets, FastMatesIsFastWithTwoTeammateChannels) {
  const DqnConfig c = preset("fast-mates");
  EXPECT_EQ(c.preset, "fast-mates");
  EXPECT_TRUE(c.teammates);
  EXPECT_FALSE(fast_preset().teammates);
  EXPECT_DOUBLE_EQ(c.dirt_threshold, 0.0);
  EXPECT_EQ(c.network, "fast");
  const auto map = test::open_map(30, 30);
  EXPECT_EQ(build_encoder(c, map, 1)->shape(), (nn::Shape{6, 21, 21}));
  DqnConfig both = c;
  both.dirt_threshold = 0.05;
  EXPECT_EQ(build_encoder(both, map, 1)->shape(), (nn::Shape{8, 21, 21}));
  DqnLearner learner(c, build_encoder(c, map, 1), 1);
  DqnLearner plain(fast_preset(), build_encoder(fast_preset(), map, 1), 1);
  EXPECT_EQ(learner.main_network().parameter_count() - plain.main_network().parameter_count(), 2u * 9 * 16);
}

TEST(Presets, FastDirtIsFastWithSixInputChannels) {
  const DqnConfig c = preset("fast-dirt");
  EXPECT_EQ(c.preset, "fast-dirt");
  EXPECT_DOUBLE_EQ(c.dirt_threshold, 0.05);
  EXPECT_EQ(c.network, "fast");
  EXPECT_EQ(c.window_half, fast_preset().window_half);
  EXPECT_DOUBLE_EQ(fast_preset().dirt_threshold, 0.0);
  const auto map = test::open_map(30, 30);
  EXPECT_EQ(build_encoder(c, map, 1)->shape(), (nn::Shape{6, 21, 21}));
  EXPECT_EQ(build_encoder(fast_preset(), map, 1)->shape(), (nn::Shape{4, 21, 21}));
  DqnLearner learner(c, build_encoder(c, map, 1), 1);
  // Only the first convolution grows: 2 more input channels of 3 x 3 for each of its 16 filters.
  DqnLearner plain(fast_preset(), build_encoder(fast_preset(), map, 1), 1);
  EXPECT_EQ(learner.main_network().parameter_count() - plain.main_network().parameter_count(), 2u * 9 * 16);
}

// The one-step corridor task of dqn_test (reward 1 for E, -1 otherwise), learnt with all three
// options on: n-step over one-step episodes, priorities, the dueling head.
TEST(DqnLearner, WithEveryOptionLearnsTheBetterActionOfAOneStepTask) {
  const auto map = test::open_map(1, 9);
  DqnConfig c = fast_plus_preset();
  c.window_half = 2;
  c.window_scale = 2;
  c.learn_start = 64;
  c.train_every = 1;
  c.target_sync_every = 20;
  c.per_beta_steps = 1'000;
  c.epsilon = {1.0, 1.0, 1};
  DqnLearner learner(c, build_encoder(c, map, 1), 42);
  const cv::Mat1f empty(1, 9, 0.0f);
  base::Rng pick(3);
  for (int i = 0; i < 1500; ++i) {
    const sim::Cell cell{0, static_cast<int>(pick.below(9))};
    const RawObservation o{std::make_shared<const std::vector<std::uint16_t>>(protocol::quantize_priority(empty)), cell};
    const int a = learner.act(o, true);
    learner.observe({o, a, a == static_cast<int>(sim::Action::E) ? 1.0f : -1.0f, o, true});
  }
  EXPECT_GT(learner.train_steps(), 1000);
  const RawObservation probe{std::make_shared<const std::vector<std::uint16_t>>(protocol::quantize_priority(empty)), {0, 0}};
  for (int col = 0; col < 9; ++col) {
    RawObservation o = probe;
    o.cell = {0, col};
    EXPECT_EQ(learner.act(o, false), static_cast<int>(sim::Action::E)) << col;
  }
}

}  // namespace
}  // namespace railsan::dqn
