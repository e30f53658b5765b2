#include "protocol/server_status.h"

#include <fmt/format.h>

#include "protocol/codec.h"

namespace railsan::protocol {

std::optional<std::string> status_error(const ServerStatus& s) {
  if (s.rejected.size() > kMaxStatusReasons) {
    return fmt::format("{} rejection reasons (at most {})", s.rejected.size(), kMaxStatusReasons);
  }
  for (const auto& [reason, count] : s.rejected) {
    if (!valid_name(reason)) return fmt::format("a rejection reason \"{}\" that is not a name", printable(reason));
  }
  const RoundTripHistogram& h = s.round_trip;
  if (h.bounds_s.size() > kMaxStatusBuckets) {
    return fmt::format("{} round trip buckets (at most {})", h.bounds_s.size(), kMaxStatusBuckets);
  }
  if (h.bounds_s.size() != h.buckets.size()) {
    return fmt::format("{} round trip bounds but {} buckets", h.bounds_s.size(), h.buckets.size());
  }
  for (std::size_t i = 0; i < h.bounds_s.size(); ++i) {
    if (!(h.bounds_s[i] > 0.0) || (i > 0 && !(h.bounds_s[i] > h.bounds_s[i - 1]))) {
      return fmt::format("round trip bound {} ({}) is not positive and above the one before", i, h.bounds_s[i]);
    }
    if ((i > 0 && h.buckets[i] < h.buckets[i - 1]) || h.buckets[i] > h.count) {
      return fmt::format("round trip bucket {} ({}) is not cumulative (count {})", i, h.buckets[i], h.count);
    }
  }
  return std::nullopt;
}

}  // namespace railsan::protocol
