// railsan/clusters as the server reads it (--crowd wifi): the sample's bytes, deserialized by
// ClusterObservationPubSubType; every cluster goes through server::observed_cluster_cell, the
// check Server::on_clusters applies, against the Termini map: a free cell, or dropped and counted.
#include <map>

#include "lockstep.h"
#include "wire_support.h"

using namespace railsan;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const auto map = fuzz::termini();
  msg::ClusterObservation o;
  if (!fuzz::deserialize<msg::ClusterObservationPubSubType>(data, size, o)) return 0;
  constexpr std::size_t kMaxObservedClusters = 100'000;  // as the server's
  if (o.seq() == 0 || o.clusters().size() > kMaxObservedClusters) return 0;
  std::map<std::string, std::uint64_t> rejected;
  std::vector<sim::Cell> cells;
  for (const msg::ObservedCluster& c : o.clusters()) {
    const char* why = nullptr;
    const auto cell = server::observed_cluster_cell(*map, c.x_m(), c.y_m(), c.radius_m(), c.people(), &why);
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
