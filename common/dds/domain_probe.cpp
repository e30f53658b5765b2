#include "dds/domain_probe.h"

#include <algorithm>
#include <cerrno>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

namespace railsan::dds {
namespace fs = std::filesystem;

namespace {
// True if binding `port` on every IPv4 address fails because someone holds it. Other failures (no
// sockets left, a sandbox without networking) say nothing about the domain.
bool udp_port_taken(int port) {
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return false;
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_ANY);
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  const bool taken = bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0 && errno == EADDRINUSE;
  close(fd);
  return taken;
}
}  // namespace

bool domain_in_use(int domain, const fs::path& shm_dir, int participants) {
  if (domain < 0 || domain > kMaxDomain) throw std::invalid_argument(fmt::format("DDS domain {}: expected 0..{}", domain, kMaxDomain));
  std::error_code ec;
  for (int p = 0; p < participants; ++p) {
    const int port = metatraffic_unicast_port(domain, p);
    if (fs::exists(shm_dir / ("fastrtps_port" + std::to_string(port)), ec) || udp_port_taken(port)) return true;
  }
  return false;
}

int pick_free_domain(std::mt19937& rng, int first, int last, const fs::path& shm_dir) {
  if (first < 0 || last > kMaxDomain || first > last) {
    throw std::invalid_argument(fmt::format("DDS domains {}..{}: expected a range within 0..{}", first, last, kMaxDomain));
  }
  std::vector<int> order(static_cast<std::size_t>(last - first + 1));
  std::iota(order.begin(), order.end(), first);
  std::shuffle(order.begin(), order.end(), rng);
  for (const int d : order) {
    if (!domain_in_use(d, shm_dir)) return d;
  }
  throw std::runtime_error(fmt::format("every DDS domain in {}..{} is in use on this host (or holds segments of killed "
                                       "processes: `fastdds shm clean`); pass --domain", first, last));
}

}  // namespace railsan::dds
