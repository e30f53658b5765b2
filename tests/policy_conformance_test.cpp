// Every registered policy (runner::robot_policies) through the same checks: it is made by its
// name, acts only within the action set A, plays the same episode for the same seed, and (for the
// policies that do not learn) a short run over real railsan processes and Fast DDS gives the same
// files as the in-process runner. A policy added to the registry is checked here without a line
// of this file changing.
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "dqn/learner.h"
#include "mapio/map_loader.h"
#include "process_support.h"
#include "runner/in_process.h"
#include "runner/policies.h"
#include "sim/seeds.h"

namespace railsan::test {
namespace {
namespace fs = std::filesystem;

constexpr int kRobots = 3;
constexpr int kSteps = 60;

std::shared_ptr<const sim::StationMap> station() {
  static const auto map = std::make_shared<const sim::StationMap>(mapio::load_station_map(default_map()));
  return map;
}

sim::SimConfig short_episodes() {
  sim::SimConfig c;
  c.episode.max_steps = kSteps;
  return c;
}

std::vector<std::unique_ptr<policy::Policy>> team(const policy::PolicyKind& kind, std::uint64_t run_seed) {
  std::vector<std::unique_ptr<policy::Policy>> policies;
  for (int k = 0; k < kRobots; ++k) {
    const std::uint64_t seed = sim::learner_seed(sim::episode_seed(run_seed, 1), static_cast<std::uint32_t>(k));
    policies.push_back(kind.make({station(), short_episodes().cleaning.footprint_radius_cells, seed, "small"}));
  }
  return policies;
}

// Every action of one episode, in step order, robot by robot.
std::vector<int> play(std::vector<std::unique_ptr<policy::Policy>>& policies, std::uint64_t episode_seed) {
  sim::Episode episode(station(), short_episodes(), kRobots, episode_seed);
  for (int k = 0; k < kRobots; ++k) policies[k]->reset(sim::agent_seed(episode_seed, k));
  std::vector<int> taken;
  while (!episode.done()) {
    const std::vector<sim::Action> actions = runner::act_all(episode, policies);
    for (sim::Action a : actions) taken.push_back(static_cast<int>(a));
    const std::vector<std::optional<sim::Action>> chosen(actions.begin(), actions.end());
    const sim::StepOutcome out = episode.step(chosen);
    for (int k = 0; k < kRobots; ++k) policies[k]->feedback(out.robots[k].reward, out.done);
  }
  return taken;
}

class PolicyConformance : public ::testing::TestWithParam<std::string> {
 protected:
  const policy::PolicyKind& kind() const { return runner::robot_policies().at(GetParam()); }
};

TEST_P(PolicyConformance, IsMadeByItsRegisteredName) {
  for (const auto& p : team(kind(), 1)) EXPECT_EQ(p->name(), GetParam());
}

TEST_P(PolicyConformance, ActsOnlyWithinTheActionSet) {
  auto policies = team(kind(), 7);
  const std::vector<int> taken = play(policies, sim::episode_seed(7, 1));
  ASSERT_EQ(taken.size(), static_cast<std::size_t>(kRobots * kSteps));  // nobody cleans the station in 60 steps
  for (int a : taken) {
    EXPECT_GE(a, 0);
    EXPECT_LT(a, sim::kActionCount);
  }
}

TEST_P(PolicyConformance, PlaysTheSameEpisodeForTheSameSeed) {
  auto first = team(kind(), 3), second = team(kind(), 3);
  EXPECT_EQ(play(first, sim::episode_seed(3, 1)), play(second, sim::episode_seed(3, 1)));
}

// A policy that does not learn keeps nothing from one episode to the next: reset(seed) gives the
// episode it gave the first time.
TEST_P(PolicyConformance, AFixedPolicyReplaysAnEpisodeAfterReset) {
  if (kind().learns) GTEST_SKIP() << GetParam() << " learns from what it is fed back";
  auto policies = team(kind(), 5);
  const std::vector<int> first = play(policies, sim::episode_seed(5, 1));
  play(policies, sim::episode_seed(5, 2));
  EXPECT_EQ(play(policies, sim::episode_seed(5, 1)), first);
}

TEST_P(PolicyConformance, BothRuntimesGiveTheSameRun) {
  if (kind().learns) GTEST_SKIP() << GetParam() << ": learning runs are compared in dds_runtime_test";
  ShmGuard shm;
  ScratchDir scratch("railsan_conformance");
  const fs::path dir = scratch.path();
  setenv("FASTRTPS_DEFAULT_PROFILES_FILE", (std::string(RAILSAN_SOURCE_DATA_DIR) + "/deploy/fastdds/shm.xml").c_str(), 1);
  const std::string run = bin("railsan") + " run --robots 2 --episodes 1 --seed 9 --set episode.max_steps=" +
                          std::to_string(kSteps) + " --policy " + GetParam() +
                          " --frame-every 0 --no-progress --log-level warn --out ";
  const int domain = test_domain(80);
  ASSERT_EQ(std::system((run + (dir / "dds").string() + " --runtime dds --domain " + std::to_string(domain) + " 2>" +
                         (dir / "dds.err").string()).c_str()), 0)
      << read_file(dir / "dds.err");
  ASSERT_EQ(std::system((run + (dir / "local").string() + " --runtime in-process").c_str()), 0);
  for (const char* file : {"steps.csv", "episodes.csv"}) {
    const std::string dds = read_file(dir / "dds" / file);
    EXPECT_GT(split_lines(dds).size(), 1u) << file;
    EXPECT_EQ(dds, read_file(dir / "local" / file)) << file;
  }
}

INSTANTIATE_TEST_SUITE_P(Registered, PolicyConformance, ::testing::ValuesIn(runner::robot_policies().names()),
                         [](const ::testing::TestParamInfo<std::string>& p) { return p.param; });

TEST(PolicyRegistry, NamesTheRegisteredPoliciesWhenAskedForAnUnknownOne) {
  try {
    runner::robot_policies().at("sweeper");
    FAIL() << "an unknown policy was made";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "unknown policy 'sweeper' (available: random, greedy, planner, sweep, lookahead, dqn)");
  }
}

TEST(PolicyRegistry, RefusesANameTwice) {
  policy::PolicyRegistry r;
  policy::register_baselines(r);
  EXPECT_THROW(policy::register_baselines(r), std::logic_error);
  EXPECT_EQ(r.names(), (std::vector<std::string>{"random", "greedy", "planner", "sweep", "lookahead"}));
}

TEST(DqnPresets, AreRegisteredOnceEachAndNamedInTheError) {
  EXPECT_EQ(dqn::preset_names(), (std::vector<std::string>{"fast", "paper", "small", "fast-nstep", "fast-per",
                                                           "fast-dueling", "fast-plus", "fast-wide", "fast-dirt",
                                                           "fast-mates", "fast-count", "fast-global",
                                                           "fast-global-max", "fast-global-mates"}));
  for (const std::string& name : dqn::preset_names()) EXPECT_EQ(dqn::preset(name).preset, name);
  try {
    dqn::preset("tiny");
    FAIL() << "an unknown preset was made";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "unknown DQN preset 'tiny' (available: fast, paper, small, fast-nstep, fast-per, "
                 "fast-dueling, fast-plus, fast-wide, fast-dirt, fast-mates, fast-count, fast-global, "
                 "fast-global-max, fast-global-mates)");
  }
}

}  // namespace
}  // namespace railsan::test
