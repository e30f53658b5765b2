#include "dqn/replay.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace railsan::dqn {

SumTree::SumTree(std::size_t capacity) : capacity_(capacity), base_(1) {
  if (capacity == 0) throw std::invalid_argument("sum tree capacity must be > 0");
  while (base_ < capacity) base_ *= 2;
  nodes_.assign(2 * base_, 0.0);
}

void SumTree::set(std::size_t leaf, double value) {
  if (leaf >= capacity_) throw std::out_of_range(fmt::format("sum tree leaf {} of {}", leaf, capacity_));
  if (!(value >= 0.0) || !std::isfinite(value)) {
    throw std::invalid_argument(fmt::format("sum tree leaf {}: value {} is not finite and >= 0", leaf, value));
  }
  std::size_t k = base_ + leaf;
  nodes_[k] = value;
  // Each parent is recomputed from its children rather than adjusted by a difference, so that
  // rounding never accumulates over millions of updates.
  for (k /= 2; k >= 1; k /= 2) nodes_[k] = nodes_[2 * k] + nodes_[2 * k + 1];
}

std::size_t SumTree::find(double prefix) const {
  if (!(total() > 0.0)) throw std::invalid_argument("sampling from a sum tree whose total is zero");
  std::size_t k = 1;
  while (k < base_) {
    const double left = nodes_[2 * k];
    // Right only when the prefix is past the left mass and there is mass to the right.
    if (prefix >= left && nodes_[2 * k + 1] > 0.0) {
      prefix -= left;
      k = 2 * k + 1;
    } else {
      k = 2 * k;
    }
  }
  return k - base_;
}

std::vector<double> importance_weights(const std::vector<double>& probabilities, std::size_t n_stored, double beta) {
  std::vector<double> w(probabilities.size());
  double largest = 0.0;
  for (std::size_t i = 0; i < w.size(); ++i) {
    w[i] = std::pow(static_cast<double>(n_stored) * probabilities[i], -beta);
    largest = std::max(largest, w[i]);
  }
  for (double& x : w) x /= largest;
  return w;
}

ReplayBuffer::ReplayBuffer(std::size_t capacity, double priority_alpha) : capacity_(capacity), alpha_(priority_alpha) {
  if (capacity == 0) throw std::invalid_argument("replay capacity must be > 0");
  if (!(priority_alpha >= 0.0) || !std::isfinite(priority_alpha)) {
    throw std::invalid_argument(fmt::format("replay priority alpha {} must be finite and >= 0", priority_alpha));
  }
  items_.reserve(std::min<std::size_t>(capacity, 1 << 16));
  if (prioritized()) tree_ = std::make_unique<SumTree>(capacity);
}

std::size_t ReplayBuffer::add(Transition t) {
  std::size_t slot = next_;
  if (items_.size() < capacity_) {
    slot = items_.size();
    items_.push_back(std::move(t));
  } else {
    items_[next_] = std::move(t);
    next_ = (next_ + 1) % capacity_;
  }
  if (prioritized()) {
    if (priorities_.size() <= slot) priorities_.resize(slot + 1);
    set_priority(slot, max_priority_);
  }
  return slot;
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

PrioritizedBatch ReplayBuffer::sample_prioritized(std::size_t n, double beta, base::Rng& rng) const {
  if (!prioritized()) throw std::logic_error("sample_prioritized on a uniform replay buffer");
  if (items_.empty() || n == 0) throw std::invalid_argument("sample needs n >= 1 and a non-empty buffer");
  PrioritizedBatch b;
  const double total = tree_->total();
  const double stratum = total / static_cast<double>(n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t slot = tree_->find((static_cast<double>(k) + rng.uniform01()) * stratum);
    b.slots.push_back(slot);
    b.probabilities.push_back(tree_->leaf(slot) / total);
  }
  b.weights = importance_weights(b.probabilities, items_.size(), beta);
  return b;
}

void ReplayBuffer::set_priority(std::size_t slot, double priority) {
  if (!prioritized()) throw std::logic_error("set_priority on a uniform replay buffer");
  if (slot >= items_.size()) throw std::out_of_range(fmt::format("replay slot {} of {}", slot, items_.size()));
  if (!(priority > 0.0) || !std::isfinite(priority)) {
    throw std::invalid_argument(fmt::format("replay slot {}: priority {} must be finite and > 0", slot, priority));
  }
  priorities_[slot] = priority;
  max_priority_ = std::max(max_priority_, priority);
  tree_->set(slot, std::pow(priority, alpha_));
}

void ReplayBuffer::restore(std::vector<Transition> slots, std::size_t next_slot, std::vector<double> priorities,
                           double max_priority) {
  if (slots.size() > capacity_) throw std::invalid_argument("replay snapshot holds more transitions than the capacity");
  if (next_slot != 0 && (slots.size() < capacity_ || next_slot >= capacity_)) {
    throw std::invalid_argument("replay snapshot's next slot does not fit its size");
  }
  if (prioritized()) {
    if (priorities.empty()) priorities.assign(slots.size(), 1.0);
    if (priorities.size() != slots.size()) {
      throw std::invalid_argument(fmt::format("replay snapshot holds {} priorities for {} transitions", priorities.size(),
                                              slots.size()));
    }
    double largest = 0.0;
    for (std::size_t i = 0; i < priorities.size(); ++i) {
      if (!(priorities[i] > 0.0) || !std::isfinite(priorities[i])) {
        throw std::invalid_argument(fmt::format("replay slot {}: priority {} must be finite and > 0", i, priorities[i]));
      }
      largest = std::max(largest, priorities[i]);
    }
    if (max_priority == 0.0) max_priority = std::max(largest, 1.0);
    if (!(max_priority >= largest) || !std::isfinite(max_priority)) {
      throw std::invalid_argument(fmt::format("replay snapshot's largest priority {} is below a slot's {}", max_priority,
                                              largest));
    }
    // Everything checked: only now does the buffer change.
    auto tree = std::make_unique<SumTree>(capacity_);
    for (std::size_t i = 0; i < priorities.size(); ++i) tree->set(i, std::pow(priorities[i], alpha_));
    tree_ = std::move(tree);
    priorities_ = std::move(priorities);
    max_priority_ = max_priority;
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
