// dds::domain_in_use / claim_free_domain / DomainClaim: the ports are computed here by hand from the RTPS formula
// (7400 + 250 d + 10 + 2 p), and "in use" is made by the test itself: a segment file in a scratch
// /dev/shm, a UDP socket it binds, a real Fast DDS participant.
#include "dds/domain_probe.h"

#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <random>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "dds/node.h"
#include "scratch_dir.h"

namespace {
namespace fs = std::filesystem;
using railsan::dds::domain_in_use;
using railsan::dds::claim_free_domain;
using railsan::dds::DomainClaim;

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
  for (int i = 0; i < 10; ++i) EXPECT_EQ(claim_free_domain(rng, first, last, shm.path()).domain(), free_one);

  touch(shm / ("fastrtps_port" + std::to_string(7400 + 250 * free_one + 10)));
  try {
    (void)claim_free_domain(rng, first, last, shm.path());
    ADD_FAILURE() << "no free domain, yet one was picked";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(std::to_string(first) + ".." + std::to_string(last)), std::string::npos) << e.what();
  }
}

TEST(DomainProbe, PicksSpreadOverTheFreeDomains) {
  railsan::test::ScratchDir shm("railsan_probe");
  std::mt19937 rng(7);
  std::set<int> seen;
  for (int i = 0; i < 50; ++i) seen.insert(claim_free_domain(rng, 1, railsan::dds::kMaxDomain, shm.path()).domain());
  EXPECT_GT(seen.size(), 20u);  // random, not the first free one every time (expected about 45 distinct)
}

// A claim holds a domain against every other claimant, in this process or another, until it is
// destroyed (or its process dies): launchers that pick at the same moment get different domains.
TEST(DomainClaim, AClaimedDomainIsNotPickedAgainUntilTheClaimEnds) {
  railsan::test::ScratchDir shm("railsan_probe");
  std::mt19937 rng(3);
  std::set<int> held;
  {
    std::vector<DomainClaim> claims;
    for (int i = 0; i < 5; ++i) {
      claims.push_back(claim_free_domain(rng, 20, 24, shm.path()));
      EXPECT_TRUE(claims.back().held());
      held.insert(claims.back().domain());
    }
    EXPECT_EQ(held, (std::set<int>{20, 21, 22, 23, 24})) << "five claims, five different domains";
    EXPECT_THROW(claim_free_domain(rng, 20, 24, shm.path()), std::runtime_error);
    EXPECT_FALSE(DomainClaim::try_claim(22, shm.path()).has_value());
    // Another process: a forked child tries each domain and reports by its exit status.
    const pid_t child = fork();
    if (child == 0) {
      int got = 0;
      for (int d = 20; d <= 24; ++d) got += DomainClaim::try_claim(d, shm.path()).has_value() ? 1 : 0;
      _exit(got);
    }
    int status = 0;
    ASSERT_EQ(waitpid(child, &status, 0), child);
    EXPECT_EQ(WEXITSTATUS(status), 0) << "another process claimed a held domain";
    DomainClaim moved = std::move(claims[0]);  // a claim moves; the moved-from one releases nothing
    claims.erase(claims.begin());
    EXPECT_TRUE(moved.held());
    EXPECT_FALSE(DomainClaim::try_claim(moved.domain(), shm.path()).has_value());
  }
  // All released: each domain can be claimed again, and a claim needs no ports or participants.
  for (int d = 20; d <= 24; ++d) EXPECT_TRUE(DomainClaim::try_claim(d, shm.path()).has_value()) << d;
  EXPECT_TRUE(fs::exists(shm / "railsan-domain-20.lock"));
  EXPECT_FALSE(domain_in_use(20, shm.path())) << "a claim is not a port";
}

// Where the lock file cannot be made, a claim is still given, unheld: picking works as before.
TEST(DomainClaim, AFolderWhereNoLockCanBeMadeGivesAnUnheldClaim) {
  const auto c = DomainClaim::try_claim(7, "/nonexistent-railsan-folder");
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->domain(), 7);
  EXPECT_FALSE(c->held());
  // A link planted where the lock file goes is not followed (nor is its target touched or locked).
  railsan::test::ScratchDir shm("railsan_probe");
  touch(shm / "target");
  fs::create_symlink(shm / "target", shm / "railsan-domain-9.lock");
  const auto linked = DomainClaim::try_claim(9, shm.path());
  ASSERT_TRUE(linked.has_value());
  EXPECT_FALSE(linked->held());
  EXPECT_EQ(fs::file_size(shm / "target"), 0u);
}

TEST(DomainProbe, OutOfRangeDomainsAreRefused) {
  EXPECT_THROW(domain_in_use(-1), std::invalid_argument);
  EXPECT_THROW(domain_in_use(233), std::invalid_argument);
  std::mt19937 rng(1);
  EXPECT_THROW(claim_free_domain(rng, 5, 4), std::invalid_argument);
  EXPECT_THROW(claim_free_domain(rng, 0, 233), std::invalid_argument);
  EXPECT_THROW(DomainClaim::try_claim(233), std::invalid_argument);
}

}  // namespace
