// The updates of a replay or of the simulated crowd, one every update_s of station time.
#include "wifi/updates.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace railsan::wifi {

UpdateStream::UpdateStream(double update_s, double window_s, double link_m, std::function<bool(const Update&)> on_update)
    : update_s_(update_s), window_s_(window_s), link_m_(link_m), on_update_(std::move(on_update)) {
  if (!(std::isfinite(update_s) && update_s > 0.0) || !(std::isfinite(window_s) && window_s > 0.0)) {
    throw std::invalid_argument(fmt::format("UpdateStream: update_s {} and window_s {} must be finite and > 0", update_s, window_s));
  }
}

void UpdateStream::add(const Position& p) {
  if (!started_) {
    started_ = true;
    next_s_ = first_s_ = p.time_s;
  }
  while (!stopped_ && p.time_s > next_s_) {
    emit();
    if (!stopped_ && recent_.empty() && p.time_s > next_s_) {
      // Nobody in the window until p: every update up to p would be empty. Skip to the first
      // period boundary at or after p (the boundaries stay where they were).
      const double periods = std::ceil((p.time_s - next_s_) / update_s_);
      next_s_ += periods * update_s_;
      skipped_s_ += periods * update_s_;
      periods_skipped_ += static_cast<std::uint64_t>(periods);
    }
  }
  recent_.push_back(p);
  ++pending_;
}

void UpdateStream::finish() {
  if (started_ && !stopped_) emit();
}

void UpdateStream::emit() {
  Update u;
  u.time_s = next_s_;
  next_s_ += update_s_;
  std::erase_if(recent_, [&](const Position& p) { return p.time_s <= u.time_s - window_s_; });
  u.people = latest_per_person(recent_, window_s_, u.time_s);
  u.clusters = cluster_positions(u.people, link_m_);
  u.seq = seq_ + 1;
  if (!on_update_(u)) {
    stopped_ = true;
    return;
  }
  seq_ = u.seq;
  pending_ = 0;
}

}  // namespace railsan::wifi
