#pragma once
#include <vector>

#include "base/rng.h"
#include "policy/policy.h"

namespace railsan::policy {

// Greedy with foresight: every sequence of `depth` moves (8^depth of them) is played on a copy of
// the priority map, each footprint cleaned as it is entered (a cell counts once per sequence), and
// the first move of the sequence that cleans the most wins: the most priority (Eq. (1) summed over
// the sequence), then the most dirty cells (priority above the clean threshold, the count the
// episode ends on); remaining ties as greedy breaks them (the priority within view_radius_cells of
// the first destination, the heading, then at random). It foresees neither spreading nor the other
// robots. A stronger hand-written baseline than greedy, to measure the learners against
// (docs/learning.md: depth 3 beat depths 4 and 5, and priority first beat dirty cells first).
class LookaheadPolicy final : public Policy {
 public:
  explicit LookaheadPolicy(int depth = 3, float clean_threshold = 0.05f, int view_radius_cells = 8)
      : depth_(depth), clean_threshold_(clean_threshold), view_radius_cells_(view_radius_cells) {}
  void reset(std::uint64_t seed) override;
  sim::Action act(const Observation& observation) override;
  std::string_view name() const override { return "lookahead"; }

 private:
  struct Gain {
    double cells = 0.0;     // dirty cells cleaned
    double priority = 0.0;  // the priority they held
    // More priority, then more dirty cells.
    bool beats(const Gain& o) const { return priority != o.priority ? priority > o.priority : cells > o.cells; }
    bool operator==(const Gain&) const = default;
  };
  // What the move `action` from `at` cleans, and the best `depth` - 1 moves after it, on `priority`
  // (left as it was found). `path` gets the cells the move enters.
  Gain gain_of(const Observation& obs, cv::Mat1f& priority, sim::Cell at, sim::Action action, int depth,
               std::vector<sim::Cell>& path) const;
  // The best gain of `depth` more moves from `at`.
  Gain best_from(const Observation& obs, cv::Mat1f& priority, sim::Cell at, int depth) const;
  // Cleans the footprints of the cells `path` enters; saves what they held on `saved`.
  Gain clean_along(const Observation& obs, cv::Mat1f& priority, const std::vector<sim::Cell>& path,
                   std::vector<std::pair<cv::Rect, cv::Mat1f>>& saved) const;
  int depth_;
  float clean_threshold_;
  int view_radius_cells_;
  base::Rng rng_;
  int heading_ = -1;
};

}  // namespace railsan::policy
