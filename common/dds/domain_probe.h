#pragma once
// Whether a DDS domain is already used on this host, and a free one to run on. Two railsan runs on
// one domain mix: each server takes the other's agents into its team and waits for actions that
// never come (measured: a 2-robot run beside a 4-robot run on domain 150 took agents 2 and 3 and
// waited 2 s at most of its steps).
#include <filesystem>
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

// A domain in [first, last] not in use on this host, tried in random order. Throws
// std::runtime_error naming the range when every one is in use.
int pick_free_domain(std::mt19937& rng, int first = 1, int last = kMaxDomain,
                     const std::filesystem::path& shm_dir = "/dev/shm");

}  // namespace railsan::dds
