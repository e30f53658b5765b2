#pragma once
#include "policy/policy.h"
#include "base/rng.h"

namespace railsan::policy {

// Best neighbouring move by priority. Each of the 8 moves is scored by what the footprint would
// clean at its destination (Eq. (1)); ties, mostly "nothing nearby", are broken by the priority
// within view_radius_cells of the destination, then by keeping the current heading, then at random.
// A blocked move scores as staying put.
class GreedyPolicy final : public Policy {
 public:
  explicit GreedyPolicy(int view_radius_cells = 8) : view_radius_cells_(view_radius_cells) {}
  void reset(std::uint64_t seed) override;
  sim::Action act(const Observation& observation) override;
  std::string_view name() const override { return "greedy"; }

 private:
  int view_radius_cells_;
  base::Rng rng_;
  int heading_ = -1;
};

}  // namespace railsan::policy
