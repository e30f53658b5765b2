#pragma once
#include "policy/policy.h"
#include "base/rng.h"

namespace railsan::policy {

// Uniform over the 8 actions: the floor every other policy must beat.
class RandomPolicy final : public Policy {
 public:
  void reset(std::uint64_t seed) override { rng_.reseed(seed); }
  sim::Action act(const Observation&) override {
    return static_cast<sim::Action>(rng_.below(sim::kActionCount));
  }
  std::string_view name() const override { return "random"; }

 private:
  base::Rng rng_;
};

}  // namespace railsan::policy
