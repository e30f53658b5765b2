#include "env/vector_core.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>

#include "base/rng.h"
#include "sim/seeds.h"

namespace railsan::env {

WorkerPool::WorkerPool(int threads) {
  if (threads < 1 || threads > 64) throw std::invalid_argument(fmt::format("threads = {} is outside 1..64", threads));
  for (int w = 1; w < threads; ++w) workers_.emplace_back([this, w] { work(w); });
}

WorkerPool::~WorkerPool() {
  {
    std::lock_guard lock(mutex_);
    stopping_.store(true, std::memory_order_release);
  }
  start_.notify_all();
  for (std::thread& t : workers_) t.join();
}

void WorkerPool::run_part(int part) {
  const int parts = threads();
  const int begin = static_cast<int>(static_cast<long>(count_) * part / parts);
  const int end = static_cast<int>(static_cast<long>(count_) * (part + 1) / parts);
  try {
    for (int i = begin; i < end; ++i) (*job_)(i);
  } catch (...) {
    std::lock_guard lock(mutex_);
    if (!error_) error_ = std::current_exception();
  }
}

namespace {

// How long a thread spins on an atomic before it sleeps on a condition variable: a batched step's
// threads meet again within tens of microseconds (the caller's Python between two steps), and a
// wake-up from a futex costs about as much as the step's own share of the work.
constexpr auto kSpin = std::chrono::microseconds(50);

template <typename Done>
bool spin_until(Done done) {
  const auto until = std::chrono::steady_clock::now() + kSpin;
  for (int i = 0;; ++i) {
    if (done()) return true;
    if ((i & 63) == 63 && std::chrono::steady_clock::now() >= until) return false;
  }
}

}  // namespace

void WorkerPool::work(int worker) {
  std::uint64_t seen = 0;
  for (;;) {
    if (!spin_until([&] { return stopping_.load(std::memory_order_acquire) ||
                                 generation_.load(std::memory_order_acquire) != seen; })) {
      std::unique_lock lock(mutex_);
      start_.wait(lock, [&] { return stopping_.load() || generation_.load() != seen; });
    }
    if (stopping_.load(std::memory_order_acquire)) return;
    seen = generation_.load(std::memory_order_acquire);
    run_part(worker);
    {
      // Under the mutex, so that a caller about to sleep on finished_ cannot miss the last one.
      std::lock_guard lock(mutex_);
      pending_.fetch_sub(1, std::memory_order_release);
    }
    finished_.notify_one();
  }
}

void WorkerPool::run(int count, const std::function<void(int)>& job) {
  {
    std::lock_guard lock(mutex_);
    count_ = count;
    job_ = &job;
    error_ = nullptr;
    pending_.store(static_cast<int>(workers_.size()), std::memory_order_relaxed);
    generation_.fetch_add(1, std::memory_order_release);  // publishes count_, job_ to the spinning workers
  }
  start_.notify_all();
  run_part(0);
  if (!spin_until([&] { return pending_.load(std::memory_order_acquire) == 0; })) {
    std::unique_lock lock(mutex_);
    finished_.wait(lock, [&] { return pending_.load() == 0; });
  }
  std::exception_ptr error;
  {
    std::lock_guard lock(mutex_);
    job_ = nullptr;
    error = error_;
  }
  if (error) std::rethrow_exception(error);
}

namespace {

std::vector<std::unique_ptr<EnvCore>> make_envs(const EnvSpec& spec, int num_envs) {
  if (num_envs < 1 || num_envs > VectorCore::kMaxEnvs) {
    throw std::invalid_argument(fmt::format("num_envs = {} is outside 1..{}", num_envs, VectorCore::kMaxEnvs));
  }
  std::vector<std::unique_ptr<EnvCore>> envs;
  for (int i = 0; i < num_envs; ++i) envs.push_back(std::make_unique<EnvCore>(spec));
  return envs;
}

}  // namespace

VectorCore::VectorCore(const EnvSpec& spec, int num_envs, int threads)
    : envs_(make_envs(spec, num_envs)),
      slot_seeds_(static_cast<std::size_t>(num_envs), 0),
      begun_(static_cast<std::size_t>(num_envs), 0),
      pool_(threads) {}

void VectorCore::begin(int i) {
  const auto s = static_cast<std::size_t>(i);
  for (int clean_starts = 0;; ++clean_starts) {
    if (clean_starts == kMaxCleanStarts) {
      throw std::invalid_argument(fmt::format(
          "env {}: the station was already clean when each of {} episodes in a row began: the config sows too "
          "little dirt for episodes to play (clusters.probability, clusters.count)",
          i, kMaxCleanStarts));
    }
    ++begun_[s];
    envs_[s]->reset(sim::episode_seed(slot_seeds_[s], static_cast<int>(begun_[s])));
    if (!envs_[s]->done()) return;
  }
}

void VectorCore::write(int i, const StepBatch& out) const {
  const EnvCore& env = *envs_[static_cast<std::size_t>(i)];
  const sim::Episode& e = env.episode();
  const std::size_t k = static_cast<std::size_t>(robots());
  const auto s = static_cast<std::size_t>(i);
  env.observations(out.observations + s * k * observation_size());
  for (std::size_t r = 0; r < k; ++r) {
    out.cells[(s * k + r) * 2] = e.robots()[r].row;
    out.cells[(s * k + r) * 2 + 1] = e.robots()[r].col;
  }
  out.clean_fraction[s] = e.metrics().clean_fraction;
  out.priority_left[s] = e.metrics().priority_left;
  out.steps[s] = e.steps_taken();
  out.episodes[s] = begun_[s];
}

void VectorCore::reset(std::uint64_t seed, const StepBatch& out) {
  started_ = false;  // until every slot has begun
  for (int i = 0; i < num_envs(); ++i) {
    slot_seeds_[static_cast<std::size_t>(i)] = base::derive_seed(seed, static_cast<std::uint64_t>(i));
    begun_[static_cast<std::size_t>(i)] = 0;
  }
  const std::size_t k = static_cast<std::size_t>(robots());
  pool_.run(num_envs(), [&](int i) {
    const auto s = static_cast<std::size_t>(i);
    begin(i);
    write(i, out);
    for (std::size_t r = 0; r < k; ++r) {
      out.rewards[s * k + r] = 0.0;
      out.terminated[s * k + r] = false;
      out.truncated[s * k + r] = false;
    }
    out.reset[s] = false;
    out.final_clean_fraction[s] = std::numeric_limits<double>::quiet_NaN();
    out.final_priority_left[s] = std::numeric_limits<double>::quiet_NaN();
    out.final_steps[s] = 0;
  });
  started_ = true;
  broken_.clear();
}

void VectorCore::step(const std::int64_t* actions, const StepBatch& out) {
  if (!started_) {
    throw std::logic_error(broken_.empty() ? "step() before reset(): call reset() first"
                                           : fmt::format("{}: call reset() first", broken_));
  }
  const std::size_t k = static_cast<std::size_t>(robots());
  for (std::size_t i = 0; i < envs_.size(); ++i) {
    for (std::size_t r = 0; r < k; ++r) {
      const std::int64_t a = actions[i * k + r];
      if (a < 0 || a >= sim::kActionCount) {
        throw std::invalid_argument(fmt::format("env {}, robot_{}: action {} is outside 0..7", i, r, a));
      }
    }
  }
  try {
    step_all(actions, out);
  } catch (const std::exception& e) {
    // Some slots stepped and some did not: the batch is no longer one step of every episode.
    started_ = false;
    broken_ = fmt::format("the last step failed half-way ({})", e.what());
    throw;
  }
}

void VectorCore::step_all(const std::int64_t* actions, const StepBatch& out) {
  const std::size_t k = static_cast<std::size_t>(robots());
  pool_.run(num_envs(), [&](int i) {
    const auto s = static_cast<std::size_t>(i);
    std::vector<int> mine(k);
    for (std::size_t r = 0; r < k; ++r) mine[r] = static_cast<int>(actions[s * k + r]);
    const sim::StepOutcome& o = envs_[s]->step(mine);
    for (std::size_t r = 0; r < k; ++r) {
      out.rewards[s * k + r] = o.robots[r].reward;
      out.terminated[s * k + r] = o.done && o.reached_goal;
      out.truncated[s * k + r] = o.done && !o.reached_goal;
    }
    out.reset[s] = o.done;
    if (o.done) {
      out.final_clean_fraction[s] = o.metrics.clean_fraction;
      out.final_priority_left[s] = o.metrics.priority_left;
      out.final_steps[s] = o.step;
      begin(i);
    } else {
      out.final_clean_fraction[s] = std::numeric_limits<double>::quiet_NaN();
      out.final_priority_left[s] = std::numeric_limits<double>::quiet_NaN();
      out.final_steps[s] = 0;
    }
    write(i, out);
  });
}

}  // namespace railsan::env
