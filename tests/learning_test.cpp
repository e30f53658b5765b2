// Learning, end to end in the in-process runner: on a small map, a DQN team trained for a minute
// cleans measurably better than a random team on seeds it never trained on.
#include <chrono>
#include <cstdio>

#include <gtest/gtest.h>

#include "dqn/dqn_policy.h"
#include "runner/in_process.h"
#include "sim_test_support.h"

namespace railsan::runner {
namespace {

struct TeamScore {
  double mean_steps = 0.0;
  double mean_clean = 0.0;
  int reached = 0;
};

TeamScore score(const RunResult& r) {
  TeamScore s;
  for (const auto& e : r.episodes) {
    s.mean_steps += e.steps;
    s.mean_clean += e.clean_fraction;
    s.reached += e.reached_goal;
  }
  s.mean_steps /= static_cast<double>(r.episodes.size());
  s.mean_clean /= static_cast<double>(r.episodes.size());
  return s;
}

constexpr int kTrainEpisodes = 80;

TEST(Learning, ATrainedDqnTeamBeatsARandomTeamOnHeldOutSeeds) {
  RunOptions o;
  o.map = test::open_map(10, 16);
  o.robots = 2;
  o.frame_every_steps = 0;
  const auto started = std::chrono::steady_clock::now();

  std::vector<std::unique_ptr<policy::Policy>> team;
  for (int k = 0; k < o.robots; ++k) {
    team.push_back(std::make_unique<dqn::DqnPolicy>(dqn::small_preset(), o.map, o.config.cleaning.footprint_radius_cells,
                                                    base::derive_seed(7, static_cast<std::uint64_t>(k))));
  }
  o.policy = "dqn";
  o.episodes = kTrainEpisodes;
  o.seed = 1;
  run_in_process(o, nullptr, nullptr, nullptr, team);
  for (auto& p : team) static_cast<dqn::DqnPolicy&>(*p).set_learning(false);

  o.episodes = 30;
  o.seed = 99;  // held out: no training episode had these clusters
  const TeamScore trained = score(run_in_process(o, nullptr, nullptr, nullptr, team));
  o.policy = "random";
  const TeamScore random = score(run_in_process(o, nullptr, nullptr, nullptr));
  o.policy = "greedy";
  const TeamScore greedy = score(run_in_process(o, nullptr, nullptr, nullptr));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  std::printf("[ measured ] %d training episodes, %.1f s; held-out mean steps: dqn %.1f, random %.1f, greedy %.1f; "
              "reached: %d, %d, %d of 30; clean: %.3f, %.3f, %.3f\n",
              kTrainEpisodes, seconds, trained.mean_steps, random.mean_steps, greedy.mean_steps, trained.reached,
              random.reached, greedy.reached, trained.mean_clean, random.mean_clean, greedy.mean_clean);
  EXPECT_LT(trained.mean_steps, 0.8 * random.mean_steps);
}

}  // namespace
}  // namespace railsan::runner
