// railsan/agent_hello as the server reads it: the sample's bytes, deserialized by
// AgentHelloPubSubType, made into a server::Hello by protocol::from_msg as the server's reader does,
// checked by protocol::hello_error against a server on the Termini map (its run id, map size and
// hash) and, when it passes, offered to a fresh AgentRegistry, which must accept it. Then the same
// hello from another participant: a duplicate.
#include "lockstep.h"
#include "protocol/wire.h"
#include "wire_support.h"

using namespace railsan;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const auto map = fuzz::termini();
  static const protocol::HelloTerms terms{protocol::kProtocolVersion, fuzz::kRunId,
                                          static_cast<std::uint32_t>(map->rows()),
                                          static_cast<std::uint32_t>(map->cols()), protocol::map_hash(*map), 1};
  msg::AgentHello h;
  if (!fuzz::deserialize<msg::AgentHelloPubSubType>(data, size, h)) return 0;
  server::Hello hello{protocol::from_msg(h), fuzz::kOwner};
  if (protocol::hello_error(hello, terms)) return 0;
  const sim::RobotBody body = protocol::hello_body(hello, terms.default_footprint_radius_cells);
  server::AgentRegistry registry;
  if (registry.offer(hello, body)) __builtin_trap();
  const server::AgentInfo* info = registry.find(h.agent_id());
  if (!info || !info->alive || !sim::valid_body(info->body)) __builtin_trap();
  // What goes into episodes.csv and the logs is a plain name: nothing that splits a row.
  if (!protocol::valid_name(info->policy) || info->policy.find_first_of(",\"\r\n") != std::string::npos) {
    __builtin_trap();
  }
  hello.owner = "another-participant";
  if (registry.offer(hello, body) != server::Rejection::kDuplicateAgent) __builtin_trap();
  (void)registry.lose(fuzz::kOwner);
  return 0;
}
