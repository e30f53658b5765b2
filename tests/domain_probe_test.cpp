// dds::domain_in_use / pick_free_domain: the ports are computed here by hand from the RTPS formula
// (7400 + 250 d + 10 + 2 p), and "in use" is made by the test itself: a segment file in a scratch
// /dev/shm, a UDP socket it binds, a real Fast DDS participant.
#include "dds/domain_probe.h"

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <fstream>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "dds/node.h"
#include "scratch_dir.h"

namespace {
namespace fs = std::filesystem;
using railsan::dds::domain_in_use;
using railsan::dds::pick_free_domain;

// A domain with nothing on it on this host right now (the host's own /dev/shm and UDP ports).
int quiet_domain(int from) {
  for (int d = from; d <= railsan::dds::kMaxDomain; ++d) {
    if (!domain_in_use(d)) return d;
  }
  return -1;
}

void touch(const fs::path& p) { std::ofstream(p) << ""; }

TEST(DomainProbe, TheWellKnownPortsAreTheRtpsOnes) {
  EXPECT_EQ(railsan::dds::metatraffic_unicast_port(0, 0), 7410);
  EXPECT_EQ(railsan::dds::metatraffic_unicast_port(150, 0), 44910);  // seen in /dev/shm beside a real server
  EXPECT_EQ(railsan::dds::metatraffic_unicast_port(42, 3), 17916);
  EXPECT_EQ(railsan::dds::metatraffic_unicast_port(232, 15), 65440);
}

TEST(DomainProbe, ASegmentOfAnyOfTheFirstParticipantsMarksTheDomain) {
  railsan::test::ScratchDir shm("railsan_probe");
  const int d = quiet_domain(42);
  ASSERT_GE(d, 0);
  EXPECT_FALSE(domain_in_use(d, shm.path()));
  touch(shm / ("fastrtps_port" + std::to_string(7400 + 250 * d + 10 + 2 * 3)));  // participant 3
  EXPECT_TRUE(domain_in_use(d, shm.path()));
  EXPECT_FALSE(domain_in_use(d, shm.path(), 3)) << "participants 0..2 only";
  const int next = d < railsan::dds::kMaxDomain ? d + 1 : d - 1;
  if (!domain_in_use(next)) {
    EXPECT_FALSE(domain_in_use(next, shm.path())) << "the segment marks domain " << d << " only";
  }
}

TEST(DomainProbe, ABoundUdpMetatrafficPortMarksTheDomain) {
  railsan::test::ScratchDir shm("railsan_probe");
  const int d = quiet_domain(60);
  ASSERT_GE(d, 0);
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_ANY);
  addr.sin_port = htons(static_cast<std::uint16_t>(7400 + 250 * d + 10));
  ASSERT_EQ(bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr), 0);
  EXPECT_TRUE(domain_in_use(d, shm.path()));
  close(fd);
  EXPECT_FALSE(domain_in_use(d, shm.path()));
}

TEST(DomainProbe, ARealParticipantMarksItsDomain) {
  const int d = quiet_domain(80);
  ASSERT_GE(d, 0);
  railsan::dds::Node node(d, "domain-probe-test");
  EXPECT_TRUE(domain_in_use(d));
}

TEST(DomainProbe, APickAvoidsEveryBusyDomainAndSaysWhenNoneIsLeft) {
  railsan::test::ScratchDir shm("railsan_probe");
  // 5 domains the host leaves alone; all but one get a segment in the scratch folder.
  int first = quiet_domain(10);
  while (first >= 0 && first + 4 <= railsan::dds::kMaxDomain &&
         [&] {
           for (int d = first; d < first + 5; ++d) {
             if (domain_in_use(d)) return true;
           }
           return false;
         }()) {
    first = quiet_domain(first + 1);
  }
  ASSERT_GE(first, 0);
  const int last = first + 4, free_one = first + 2;
  for (int d = first; d <= last; ++d) {
    if (d != free_one) touch(shm / ("fastrtps_port" + std::to_string(7400 + 250 * d + 10)));
  }
  std::mt19937 rng(1);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(pick_free_domain(rng, first, last, shm.path()), free_one);

  touch(shm / ("fastrtps_port" + std::to_string(7400 + 250 * free_one + 10)));
  try {
    pick_free_domain(rng, first, last, shm.path());
    ADD_FAILURE() << "no free domain, yet one was picked";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(std::to_string(first) + ".." + std::to_string(last)), std::string::npos) << e.what();
  }
}

TEST(DomainProbe, PicksSpreadOverTheFreeDomains) {
  railsan::test::ScratchDir shm("railsan_probe");
  std::mt19937 rng(7);
  std::set<int> seen;
  for (int i = 0; i < 50; ++i) seen.insert(pick_free_domain(rng, 1, railsan::dds::kMaxDomain, shm.path()));
  EXPECT_GT(seen.size(), 20u);  // random, not the first free one every time (expected about 45 distinct)
}

TEST(DomainProbe, OutOfRangeDomainsAreRefused) {
  EXPECT_THROW(domain_in_use(-1), std::invalid_argument);
  EXPECT_THROW(domain_in_use(233), std::invalid_argument);
  std::mt19937 rng(1);
  EXPECT_THROW(pick_free_domain(rng, 5, 4), std::invalid_argument);
  EXPECT_THROW(pick_free_domain(rng, 0, 233), std::invalid_argument);
}

}  // namespace
