// The guard of an agent's readers (dds/agent_guard.h) and the server's partition rule
// (protocol/messages.h), without DDS: which samples may take an agent's one instance.
#include <cstdint>
#include <optional>
#include <string>

#include <gtest/gtest.h>

#include "protocol/messages.h"
#include "dds/agent_guard.h"

namespace railsan {
namespace {
using dds::GuardDrop;

TEST(AgentGuard, ReadsTheKeyInTheEncapsulationsByteOrderAndRefusesTheRest) {
  const std::uint8_t le[] = {0x00, 0x01, 0, 0, 0x2a, 0x01, 0, 0};  // CDR_LE, 0x012a = 298
  const std::uint8_t be[] = {0x00, 0x00, 0, 0, 0, 0, 0x01, 0x2a};  // CDR_BE, 298
  const std::uint8_t pl[] = {0x00, 0x03, 0, 0, 0x2a, 0x01, 0, 0};  // PL_CDR_LE: not plain CDR
  EXPECT_EQ(protocol::agent_id_of(le, sizeof le), 298u);
  EXPECT_EQ(protocol::agent_id_of(be, sizeof be), 298u);
  EXPECT_EQ(protocol::agent_id_of(pl, sizeof pl), std::nullopt);
  EXPECT_EQ(protocol::agent_id_of(le, 7), std::nullopt);
  EXPECT_EQ(protocol::agent_id_of(nullptr, 8), std::nullopt);
}

TEST(AgentGuard, AnAgentsReaderAdmitsItsOwnIdOnly) {
  const std::uint8_t id298[] = {0x00, 0x01, 0, 0, 0x2a, 0x01, 0, 0, 0xff, 0xff};
  const std::uint8_t id299[] = {0x00, 0x01, 0, 0, 0x2b, 0x01, 0, 0};
  EXPECT_EQ(protocol::admit(id298, sizeof id298, 298), std::nullopt);
  EXPECT_EQ(protocol::admit(id299, sizeof id299, 298), GuardDrop::kNotThisAgent);
  EXPECT_EQ(protocol::admit(id298, 5, 298), GuardDrop::kMalformed);
}

TEST(ReaderCounts, AddUpOverTheReadersOfOneTopic) {
  dds::ReaderCounts c;
  c.evaluated = 10000;
  c.dropped[static_cast<std::size_t>(GuardDrop::kNotThisAgent)] = 600;
  c.dropped[static_cast<std::size_t>(GuardDrop::kMalformed)] = 4;
  c.taken = 9000;
  c.lost = 3;
  c.rejected = 7;
  EXPECT_EQ(c.dropped_total(), 604u);
  dds::ReaderCounts sum;
  sum += c;
  sum += c;
  EXPECT_EQ(sum.evaluated, 20000u);
  EXPECT_EQ(sum.dropped_total(), 1208u);
  EXPECT_EQ(sum.taken, 18000u);
  EXPECT_EQ(sum.lost, 6u);
  EXPECT_EQ(sum.rejected, 14u);
}

TEST(AgentPartition, OnlyTheCanonicalNameOfOneAgentCounts) {
  EXPECT_EQ(protocol::agent_of_partition("agent/0"), 0u);
  EXPECT_EQ(protocol::agent_of_partition("agent/4294967295"), 4294967295u);
  for (const char* bad : {"agent/", "agent/*", "agent/01", "agent/4294967296", "agent/-1", "agent/1 ", "agent/1a", "*",
                          "Agent/1", "agent/99999999999"}) {
    EXPECT_EQ(protocol::agent_of_partition(bad), std::nullopt) << bad;
  }
}

}  // namespace
}  // namespace railsan
