#pragma once
// Whether a DDS domain is already used on this host, and a free one to run on. Two railsan runs on
// one domain mix: each server takes the other's agents into its team and waits for actions that
// never come (measured: a 2-robot run beside a 4-robot run on domain 150 took agents 2 and 3 and
// waited 2 s at most of its steps).
#include <filesystem>
#include <optional>
#include <random>

namespace railsan::dds {

// Fast DDS's well-known ports (RTPS 2.x, section 9.6.1.1): a participant with id p on domain d
// listens for metatraffic on unicast port 7400 + 250 d + 10 + 2 p, over UDP and, as a segment
// named fastrtps_port<port> in /dev/shm, over shared memory.
constexpr int metatraffic_unicast_port(int domain, int participant) { return 7400 + 250 * domain + 10 + 2 * participant; }
inline constexpr int kMaxDomain = 232;  // the largest domain whose ports fit in 16 bits

// True if a participant of the first `participants` ids is on `domain` on this host: its shared-
// memory port segment exists in `shm_dir`, or its UDP metatraffic port is taken. A segment left by a
// killed process counts as in use too (`railsan run` removes its own children's: clean_shared_memory).
bool domain_in_use(int domain, const std::filesystem::path& shm_dir = "/dev/shm", int participants = 16);

// A launcher's claim on a domain, from the moment it picks the domain until it has no more use for
// it: an exclusive lock (flock) on the empty file railsan-domain-<d>.lock in `shm_dir`, released when
// the claim is destroyed or its process dies, and never inherited by children. Between the pick and
// the first participant there are no ports yet to show the domain in use; the claim closes that
// window, so that launchers started at the same moment (`railsan run` several times at once, tests
// in parallel) never share a domain. The lock files stay behind (empty, one per domain at most).
class DomainClaim {
 public:
  DomainClaim() = default;
  DomainClaim(DomainClaim&& other) noexcept;
  DomainClaim& operator=(DomainClaim&& other) noexcept;
  DomainClaim(const DomainClaim&) = delete;
  DomainClaim& operator=(const DomainClaim&) = delete;
  ~DomainClaim();

  // The claim on `domain`, or nothing when another process holds one. Where no lock file can be
  // made or opened (a read-only `shm_dir`, a link in its place), an unheld claim: the domain,
  // without the lock (as before claims).
  static std::optional<DomainClaim> try_claim(int domain, const std::filesystem::path& shm_dir = "/dev/shm");
  // `domain` without a lock: for a domain given by the user, which is used whether claimed or not.
  static DomainClaim unheld(int domain);
  int domain() const { return domain_; }
  bool held() const { return fd_ >= 0; }

 private:
  DomainClaim(int domain, int fd) : domain_(domain), fd_(fd) {}
  int domain_ = -1;
  int fd_ = -1;
};

// A domain in [first, last] that is not in use on this host and that no other launcher has
// claimed, tried in random order, claimed. Throws std::runtime_error naming the range when every
// one is in use or claimed.
DomainClaim claim_free_domain(std::mt19937& rng, int first = 1, int last = kMaxDomain,
                              const std::filesystem::path& shm_dir = "/dev/shm");

}  // namespace railsan::dds
