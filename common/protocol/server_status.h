#pragma once
// railsan/server_status as a plain struct: the server's counters that no other topic carries (its
// rejections by reason, agents alive and lost, the lockstep round trip as a histogram), for
// observers such as railsan-dashboard. The histogram's bounds are fixed here, once.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace railsan::protocol {

// Upper bounds (seconds) of the lockstep round trip histogram: 100 us to 2.5 s, 1-2.5-5 per
// decade (the round trip is ~0.5 ms on shared memory and up to --action-timeout-ms with a silent agent).
inline constexpr std::array<double, 14> kRoundTripBoundsS{0.0001, 0.00025, 0.0005, 0.001, 0.0025, 0.005, 0.01,
                                                          0.025,  0.05,    0.1,    0.25,  0.5,    1.0,   2.5};

// A cumulative histogram in Prometheus's sense: bucket i counts the samples <= bounds[i].
struct RoundTripHistogram {
  std::vector<double> bounds_s{kRoundTripBoundsS.begin(), kRoundTripBoundsS.end()};
  std::vector<std::uint64_t> buckets = std::vector<std::uint64_t>(kRoundTripBoundsS.size(), 0);
  std::uint64_t count = 0;
  double sum_s = 0.0;

  void add(double seconds) {
    for (std::size_t i = 0; i < bounds_s.size(); ++i) {
      if (seconds <= bounds_s[i]) ++buckets[i];
    }
    ++count;
    sum_s += seconds;
  }
};

struct ServerStatus {
  std::uint32_t run_id = 0;
  std::uint32_t episode = 0;
  std::uint32_t step = 0;
  std::uint32_t agents_alive = 0;
  std::uint64_t agents_lost = 0;
  std::uint64_t steps_played = 0;
  std::uint64_t steps_with_missing_actions = 0;
  std::vector<std::pair<std::string, std::uint64_t>> rejected;  // reason, count
  RoundTripHistogram round_trip;
};

// Limits of a status an observer accepts (a hostile writer must not make it hold much).
inline constexpr std::size_t kMaxStatusReasons = 64;
inline constexpr std::size_t kMaxStatusBuckets = 64;

// Why a status off the wire cannot be shown: more reasons or buckets than the limits, a reason
// that is not a valid name, bounds and buckets of different lengths, bounds not ascending, or
// buckets that are not cumulative (decreasing, or above the count). nullopt for a sound one.
std::optional<std::string> status_error(const ServerStatus& status);

}  // namespace railsan::protocol
