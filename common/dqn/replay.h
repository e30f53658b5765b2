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
};

struct Transition {
  RawObservation state;
  int action = 0;
  float reward = 0.0f;
  RawObservation next;
  bool done = false;  // next is terminal: no bootstrap from it
};

class ReplayBuffer {
 public:
  explicit ReplayBuffer(std::size_t capacity);
  // Adds a transition; once full, it replaces the oldest.
  void add(Transition t);
  std::size_t size() const { return items_.size(); }
  std::size_t capacity() const { return capacity_; }
  // The i-th oldest transition (0 = oldest kept).
  const Transition& at(std::size_t i) const;
  // n transitions drawn uniformly with replacement (n >= 1, the buffer not empty).
  std::vector<const Transition*> sample(std::size_t n, base::Rng& rng) const;

  // Slot-level access for checkpoints: restore(slots, next_slot) rebuilds a buffer that samples
  // exactly as this one does. restore throws std::invalid_argument for an impossible layout.
  std::size_t slots() const { return items_.size(); }
  const Transition& slot(std::size_t i) const { return items_.at(i); }
  std::size_t next_slot() const { return next_; }
  void restore(std::vector<Transition> slots, std::size_t next_slot);

 private:
  std::size_t capacity_;
  std::size_t next_ = 0;  // where the next add goes once full
  std::vector<Transition> items_;
};

// Linear decay from `start` to `end` over `decay_steps`, then constant.
struct EpsilonSchedule {
  double start = 1.0;
  double end = 0.05;
  long decay_steps = 10'000;
  double at(long step) const;
};

}  // namespace railsan::dqn
