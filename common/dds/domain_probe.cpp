#include "dds/domain_probe.h"

#include <algorithm>
#include <cerrno>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/file.h>
#include <sys/socket.h>
#include <unistd.h>

namespace railsan::dds {
namespace fs = std::filesystem;

namespace {
fs::path claim_file(int domain, const fs::path& shm_dir) {
  return shm_dir / ("railsan-domain-" + std::to_string(domain) + ".lock");
}

void check_domain(int domain) {
  if (domain < 0 || domain > kMaxDomain) throw std::invalid_argument(fmt::format("DDS domain {}: expected 0..{}", domain, kMaxDomain));
}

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
  check_domain(domain);
  std::error_code ec;
  for (int p = 0; p < participants; ++p) {
    const int port = metatraffic_unicast_port(domain, p);
    if (fs::exists(shm_dir / ("fastrtps_port" + std::to_string(port)), ec) || udp_port_taken(port)) return true;
  }
  return false;
}

DomainClaim::DomainClaim(DomainClaim&& other) noexcept : domain_(other.domain_), fd_(other.fd_) { other.fd_ = -1; }

DomainClaim& DomainClaim::operator=(DomainClaim&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) close(fd_);
    domain_ = other.domain_;
    fd_ = other.fd_;
    other.fd_ = -1;
  }
  return *this;
}

DomainClaim::~DomainClaim() {
  if (fd_ >= 0) close(fd_);  // closing the only descriptor of the open file releases its lock
}

std::optional<DomainClaim> DomainClaim::try_claim(int domain, const fs::path& shm_dir) {
  check_domain(domain);
  // Read-only is enough for a lock, and opens a lock file that another user made (0644 under umask 022).
  const int fd = open(claim_file(domain, shm_dir).c_str(), O_RDONLY | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0666);
  if (fd < 0) return DomainClaim(domain, -1);
  if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
    close(fd);
    return std::nullopt;
  }
  return DomainClaim(domain, fd);
}

DomainClaim DomainClaim::unheld(int domain) {
  check_domain(domain);
  return DomainClaim(domain, -1);
}

DomainClaim claim_free_domain(std::mt19937& rng, int first, int last, const fs::path& shm_dir) {
  if (first < 0 || last > kMaxDomain || first > last) {
    throw std::invalid_argument(fmt::format("DDS domains {}..{}: expected a range within 0..{}", first, last, kMaxDomain));
  }
  std::vector<int> order(static_cast<std::size_t>(last - first + 1));
  std::iota(order.begin(), order.end(), first);
  std::shuffle(order.begin(), order.end(), rng);
  for (const int d : order) {
    if (domain_in_use(d, shm_dir)) continue;
    // Claimed, then looked at again: a launcher that claimed it and started its processes since.
    if (auto claim = DomainClaim::try_claim(d, shm_dir); claim && !domain_in_use(d, shm_dir)) return std::move(*claim);
  }
  throw std::runtime_error(fmt::format("every DDS domain in {}..{} is in use or claimed on this host (or holds segments of "
                                       "killed processes: `fastdds shm clean`); pass --domain", first, last));
}

}  // namespace railsan::dds
