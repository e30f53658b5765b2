// railsan/agent_hello as the server reads it: the sample's bytes, deserialized by
// AgentHelloPubSubType, made into a server::Hello by protocol::from_msg as the server's reader does, and offered to the
// AgentRegistry of a server on the Termini map (its run id, map size and hash), which accepts it or
// names a Rejection. Then the same hello from another participant (a duplicate, or a restart).
#include "lockstep.h"
#include "protocol/wire.h"
#include "wire_support.h"

using namespace railsan;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const auto map = fuzz::termini();
  static const std::uint64_t hash = protocol::map_hash(*map);
  msg::AgentHello h;
  if (!fuzz::deserialize<msg::AgentHelloPubSubType>(data, size, h)) return 0;
  server::AgentRegistry registry(protocol::kProtocolVersion, fuzz::kRunId, static_cast<std::uint32_t>(map->rows()),
                                 static_cast<std::uint32_t>(map->cols()), hash, 1);
  server::Hello hello{protocol::from_msg(h), fuzz::kOwner};
  const auto first = registry.offer(hello);
  if (!first) {
    const server::AgentInfo* info = registry.find(h.agent_id());
    if (!info || !info->alive || !sim::valid_body(info->body)) __builtin_trap();
    // What goes into episodes.csv and the logs is a plain name: nothing that splits a row.
    if (!protocol::valid_name(info->policy) || info->policy.find_first_of(",\"\r\n") != std::string::npos) {
      __builtin_trap();
    }
  }
  hello.owner = "another-participant";
  (void)registry.offer(hello);
  (void)registry.lose(fuzz::kOwner);
  return 0;
}
