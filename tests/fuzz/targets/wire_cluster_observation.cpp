// railsan/clusters as the server reads it (--crowd wifi): the sample's bytes, deserialized by
// ClusterObservationPubSubType and protocol::from_msg; every cluster goes through
// protocol::observed_cluster_cell, the check the server applies, against the Termini map: a free
// cell, or dropped and counted.
#include <map>

#include "protocol/wire.h"
#include "wire_support.h"

using namespace railsan;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const auto map = fuzz::termini();
  msg::ClusterObservation m;
  if (!fuzz::deserialize<msg::ClusterObservationPubSubType>(data, size, m)) return 0;
  const protocol::ClusterObservation o = protocol::from_msg(m);
  if (o.seq == 0 || o.clusters.size() > protocol::kMaxObservedClusters) return 0;
  std::map<std::string, std::uint64_t> rejected;
  std::vector<sim::Cell> cells;
  for (const protocol::ObservedCluster& c : o.clusters) {
    const char* why = nullptr;
    const auto cell = protocol::observed_cluster_cell(*map, c, &why);
    if (!cell) {
      if (why == nullptr) __builtin_trap();
      ++rejected[why];
      continue;
    }
    if (!map->is_free(*cell)) __builtin_trap();
    cells.push_back(*cell);
  }
  return 0;
}
