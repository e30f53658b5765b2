#pragma once
// Per-robot experience replay. An observation is what crossed the wire — the 16-bit priority map
// and the robot's cell — shared between consecutive transitions (s' of one step is s of the next),
// and encoded into network input only when sampled, so that 10^4 transitions of the paper's full
// state cost ~350 MB instead of ~1.4 GB as floats.
#include <cstdint>
#include <memory>
#include <vector>

#include "base/rng.h"
#include "sim/station_map.h"

namespace railsan::dqn {

struct RawObservation {
  std::shared_ptr<const std::vector<std::uint16_t>> priority_q;  // row-major, q / 65535
  sim::Cell cell;
  // The other robots' cells (the teammate channels' input, DqnConfig::teammates); empty otherwise.
  std::vector<sim::Cell> mates = {};
};

struct Transition {
  RawObservation state;
  int action = 0;
  float reward = 0.0f;
  RawObservation next;
  bool done = false;  // next is terminal: no bootstrap from it
  // Steps from state to next: reward is the discounted sum of that many rewards and the bootstrap
  // from next is discounted by gamma^horizon (n-step returns; 1 for a one-step transition).
  int horizon = 1;
};

// A binary tree of sums over `capacity` non-negative leaves: set a leaf, read the total, and find
// the leaf where a running sum crosses a value, each in O(log capacity). Prioritized replay
// samples slot i with probability leaf(i) / total() through find.
class SumTree {
 public:
  explicit SumTree(std::size_t capacity);
  void set(std::size_t leaf, double value);  // value >= 0 and finite, else std::invalid_argument
  double leaf(std::size_t i) const { return nodes_[base_ + i]; }
  double total() const { return nodes_[1]; }
  std::size_t capacity() const { return capacity_; }
  // The leaf i with leaf(0) + ... + leaf(i - 1) <= prefix < leaf(0) + ... + leaf(i), never a zero
  // leaf (a prefix at or past the total, as rounding can give, finds the last positive one).
  // Throws std::invalid_argument when the total is zero.
  std::size_t find(double prefix) const;

 private:
  std::size_t capacity_;
  std::size_t base_;          // the first leaf's node (a power of two >= capacity)
  std::vector<double> nodes_;  // nodes_[1] is the root; node k's children are 2k and 2k + 1
};

// Importance-sampling weights of prioritized replay (Schaul et al. 2016): w_i = (N P(i))^-beta,
// divided by the largest of them so that they only ever scale a sample's update down.
std::vector<double> importance_weights(const std::vector<double>& probabilities, std::size_t n_stored, double beta);

// A batch drawn by priority: the slots, each one's probability, and its normalised weight.
struct PrioritizedBatch {
  std::vector<std::size_t> slots;
  std::vector<double> probabilities;
  std::vector<double> weights;
};

class ReplayBuffer {
 public:
  // priority_alpha > 0 makes the buffer prioritized: slot i is drawn with probability
  // p_i^alpha / sum_j p_j^alpha, p_i its priority; 0 keeps uniform sampling only.
  explicit ReplayBuffer(std::size_t capacity, double priority_alpha = 0.0);
  // Adds a transition; once full, it replaces the oldest. In a prioritized buffer it gets the
  // largest priority seen so far (1 at first), so that every transition is replayed at least soon.
  // Returns the slot it went to.
  std::size_t add(Transition t);
  std::size_t size() const { return items_.size(); }
  std::size_t capacity() const { return capacity_; }
  // The i-th oldest transition (0 = oldest kept).
  const Transition& at(std::size_t i) const;
  // n transitions drawn uniformly with replacement (n >= 1, the buffer not empty).
  std::vector<const Transition*> sample(std::size_t n, base::Rng& rng) const;

  // Prioritized replay (priority_alpha > 0, else std::logic_error): n slots, one from each of n
  // equal strata of the priority mass (proportional sampling with less variance), and their
  // importance weights for `beta`.
  bool prioritized() const { return alpha_ > 0.0; }
  double priority_alpha() const { return alpha_; }
  PrioritizedBatch sample_prioritized(std::size_t n, double beta, base::Rng& rng) const;
  // Sets a slot's priority (> 0 and finite, else std::invalid_argument), e.g. |TD error| + epsilon.
  void set_priority(std::size_t slot, double priority);
  double priority(std::size_t slot) const { return priorities_.at(slot); }
  double max_priority() const { return max_priority_; }

  // Slot-level access for checkpoints: restore(slots, next_slot, priorities) rebuilds a buffer
  // that samples exactly as this one does. `priorities` is one per slot, or empty: a prioritized
  // buffer then gives every slot priority 1 (a file written without them); a uniform buffer
  // ignores them. max_priority is what the next added transition gets (0: the largest of
  // `priorities`, or 1). restore throws std::invalid_argument for an impossible layout or priority.
  std::size_t slots() const { return items_.size(); }
  const Transition& slot(std::size_t i) const { return items_.at(i); }
  std::size_t next_slot() const { return next_; }
  void restore(std::vector<Transition> slots, std::size_t next_slot, std::vector<double> priorities = {},
               double max_priority = 0.0);

 private:
  std::size_t capacity_;
  std::size_t next_ = 0;  // where the next add goes once full
  std::vector<Transition> items_;
  double alpha_ = 0.0;
  std::vector<double> priorities_;  // per slot, prioritized buffers only
  double max_priority_ = 1.0;
  std::unique_ptr<SumTree> tree_;   // p^alpha per slot, prioritized buffers only
};

// Linear decay from `start` to `end` over `decay_steps`, then constant.
struct EpsilonSchedule {
  double start = 1.0;
  double end = 0.05;
  long decay_steps = 10'000;
  double at(long step) const;
};

}  // namespace railsan::dqn
