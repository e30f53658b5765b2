// common/env: the threads under vector_env, and the environment core's refusals.
#include <atomic>
#include <chrono>
#include <thread>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "env/env_core.h"
#include "env/vector_core.h"
#include "sim_test_support.h"

namespace railsan::env {
namespace {

// Every index of every run is done exactly once, by whichever thread, for every pool size and for
// counts below, at and above the thread count; runs follow each other without a pause, so that
// the workers meet a new run while still spinning and also after they have gone to sleep.
TEST(WorkerPool, RunsEveryIndexExactlyOncePerRun) {
  for (int threads = 1; threads <= 4; ++threads) {
    WorkerPool pool(threads);
    EXPECT_EQ(pool.threads(), threads);
    for (int run = 0; run < 400; ++run) {
      const int count = run % 19;
      std::vector<std::atomic<int>> hits(static_cast<std::size_t>(count));
      pool.run(count, [&](int i) { hits[static_cast<std::size_t>(i)].fetch_add(1); });
      for (int i = 0; i < count; ++i) ASSERT_EQ(hits[static_cast<std::size_t>(i)].load(), 1) << threads << " " << run;
      if (run % 100 == 99) std::this_thread::sleep_for(std::chrono::milliseconds(2));  // past the spin
    }
  }
}

TEST(WorkerPool, AJobsExceptionReachesTheCallerAndThePoolGoesOn) {
  WorkerPool pool(3);
  EXPECT_THROW(pool.run(9, [](int i) {
    if (i == 7) throw std::invalid_argument("seven");
  }),
               std::invalid_argument);
  std::atomic<int> sum = 0;
  pool.run(9, [&](int i) { sum += i; });
  EXPECT_EQ(sum.load(), 36);
  EXPECT_THROW(WorkerPool(0), std::invalid_argument);
  EXPECT_THROW(WorkerPool(65), std::invalid_argument);
}

EnvSpec spec_of(int robots) {
  EnvSpec spec;
  spec.map = test::drawn_map({"......", "..##..", "......"});
  spec.robots = robots;
  spec.config.clusters.count = 2;  // dirt on a station this small, whatever the seed
  return spec;
}

TEST(EnvCore, RefusesTeamsTheStationCannotHoldAndActionsOutOfRange) {
  EXPECT_THROW(EnvCore(spec_of(0)), std::invalid_argument);
  EXPECT_THROW(EnvCore(spec_of(17)), std::invalid_argument);  // 16 free cells
  EnvCore env(spec_of(2));
  const std::vector<int> fine{0, 4}, bad{0, 8}, short_{1};
  EXPECT_THROW(env.step(fine), std::logic_error);  // before reset()
  env.reset(7);
  EXPECT_THROW(env.step(bad), std::invalid_argument);
  EXPECT_THROW(env.step(short_), std::invalid_argument);
  EXPECT_EQ(env.episode().steps_taken(), 0);  // nothing of a refused step happened
  env.step(fine);
  EXPECT_EQ(env.episode().steps_taken(), 1);
}

}  // namespace
}  // namespace railsan::env
