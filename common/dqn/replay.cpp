#include "dqn/replay.h"

#include <algorithm>
#include <stdexcept>

namespace railsan::dqn {

ReplayBuffer::ReplayBuffer(std::size_t capacity) : capacity_(capacity) {
  if (capacity == 0) throw std::invalid_argument("replay capacity must be > 0");
  items_.reserve(std::min<std::size_t>(capacity, 1 << 16));
}

void ReplayBuffer::add(Transition t) {
  if (items_.size() < capacity_) {
    items_.push_back(std::move(t));
    return;
  }
  items_[next_] = std::move(t);
  next_ = (next_ + 1) % capacity_;
}

const Transition& ReplayBuffer::at(std::size_t i) const {
  if (i >= items_.size()) throw std::out_of_range("replay index out of range");
  return items_[(items_.size() < capacity_ ? i : (next_ + i) % capacity_)];
}

std::vector<const Transition*> ReplayBuffer::sample(std::size_t n, base::Rng& rng) const {
  if (items_.empty() || n == 0) throw std::invalid_argument("sample needs n >= 1 and a non-empty buffer");
  std::vector<const Transition*> out(n);
  for (auto& p : out) p = &items_[rng.below(items_.size())];
  return out;
}

void ReplayBuffer::restore(std::vector<Transition> slots, std::size_t next_slot) {
  if (slots.size() > capacity_) throw std::invalid_argument("replay snapshot holds more transitions than the capacity");
  if (next_slot != 0 && (slots.size() < capacity_ || next_slot >= capacity_)) {
    throw std::invalid_argument("replay snapshot's next slot does not fit its size");
  }
  items_ = std::move(slots);
  next_ = next_slot;
}

double EpsilonSchedule::at(long step) const {
  if (decay_steps <= 0 || step >= decay_steps) return end;
  if (step <= 0) return start;
  return start + (end - start) * static_cast<double>(step) / static_cast<double>(decay_steps);
}

}  // namespace railsan::dqn
