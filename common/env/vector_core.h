#pragma once
// Many episodes of one environment stepped together on threads (EnvPool's idea, for
// python/railsan's vector_env): the caller hands in every robot's action of every episode and
// gets every field back as one array, agents along an axis. A finished episode is begun again at
// once from the next seed of its own sequence, and the step says so (StepBatch::reset).
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "env/env_core.h"

namespace railsan::env {

// A fixed set of threads that run one job on every part of a range and wait for all of them: the
// caller's thread takes a part too, so `threads` = 1 runs everything on the caller's thread.
class WorkerPool {
 public:
  explicit WorkerPool(int threads);  // 1..64
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int threads() const { return static_cast<int>(workers_.size()) + 1; }
  // job(i) for every i in [0, count), spread over the threads in contiguous parts; returns when
  // all are done and rethrows the first exception a job threw.
  void run(int count, const std::function<void(int)>& job);

 private:
  void work(int worker);
  void run_part(int part);

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_, finished_;
  // Atomics, so that a thread can spin on them before it sleeps; written under mutex_.
  std::atomic<std::uint64_t> generation_ = 0;
  std::atomic<int> pending_ = 0;
  std::atomic<bool> stopping_ = false;
  int count_ = 0;
  const std::function<void(int)>* job_ = nullptr;
  std::exception_ptr error_;
};

// Where a batched step writes, each of its arrays owned by the caller (numpy arrays in Python):
// observations num_envs x robots x observation_size; rewards, terminated, truncated and cells
// (row, col) num_envs x robots (x 2); the rest num_envs.
struct StepBatch {
  float* observations = nullptr;
  double* rewards = nullptr;
  bool* terminated = nullptr;
  bool* truncated = nullptr;
  std::int32_t* cells = nullptr;
  double* clean_fraction = nullptr;
  double* priority_left = nullptr;
  std::int32_t* steps = nullptr;        // steps taken in the episode the observation belongs to
  std::int64_t* episodes = nullptr;     // episodes begun by this slot so far
  bool* reset = nullptr;                // this step ended an episode and began the next
  double* final_clean_fraction = nullptr;  // of the episode that ended (NaN where none did)
  std::int32_t* final_steps = nullptr;     // its steps (0 where none ended)
  double* final_priority_left = nullptr;   // NaN where none ended
};

class VectorCore {
 public:
  // Throws std::invalid_argument for num_envs outside 1..kMaxEnvs or threads outside 1..64 (and
  // what validate(spec) throws).
  VectorCore(const EnvSpec& spec, int num_envs, int threads);
  static constexpr int kMaxEnvs = 4096;

  int num_envs() const { return static_cast<int>(envs_.size()); }
  int robots() const { return envs_.front()->robots(); }
  int threads() const { return pool_.threads(); }
  std::size_t observation_size() const { return envs_.front()->observation_size(); }
  nn::Shape observation_shape() const { return envs_.front()->observation_shape(); }
  const EnvCore& env(int i) const { return *envs_.at(static_cast<std::size_t>(i)); }

  // Slot i plays the episodes sim::episode_seed(base::derive_seed(seed, i), 1), (…, 2), …, in turn.
  // Fills every field but rewards (0), terminated and truncated (false) and the final_* ones.
  void reset(std::uint64_t seed, const StepBatch& out);
  // actions: num_envs x robots indices, each 0..7 (checked first; std::invalid_argument naming the
  // slot, the robot and the value, and nothing is stepped). Throws std::logic_error before reset().
  // When a slot's next episode cannot begin (begin()), the exception goes out and the batch needs a
  // reset(): until then step() throws std::logic_error saying why.
  void step(const std::int64_t* actions, const StepBatch& out);

 private:
  // The slot's next episode. One that is at its goal before the first step (no dirt was sown) has
  // nothing to play: it is counted and the next one begun; kMaxCleanStarts of them in a row throw
  // std::invalid_argument (a config that sows little or no dirt: with 98% of episodes clean at the
  // start, 1000 in a row happen once in 10^9 begins).
  void begin(int i);
  static constexpr int kMaxCleanStarts = 1000;
  void write(int i, const StepBatch& out) const;
  void step_all(const std::int64_t* actions, const StepBatch& out);

  std::vector<std::unique_ptr<EnvCore>> envs_;
  std::vector<std::uint64_t> slot_seeds_;
  std::vector<std::int64_t> begun_;
  WorkerPool pool_;
  bool started_ = false;
  std::string broken_;  // why step() needs a reset() first, once a step failed half-way
};

}  // namespace railsan::env
