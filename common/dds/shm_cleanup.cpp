#include "dds/shm_cleanup.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <fstream>
#include <string>

namespace railsan::dds {
namespace fs = std::filesystem;

namespace {
bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}
bool starts_with(const std::string& s, const std::string& head) { return s.rfind(head, 0) == 0; }

// The name of a file in `shm_dir` that `path` (from /proc: a link target or a mapping) points at.
std::string file_in(const fs::path& shm_dir, std::string path) {
  const std::string prefix = shm_dir.string() + "/";
  if (!starts_with(path, prefix)) return {};
  if (ends_with(path, " (deleted)")) path.resize(path.size() - 10);
  path.erase(0, prefix.size());
  return path.find('/') == std::string::npos ? path : std::string();
}

// Whether another open file description holds a flock on `file` (Fast DDS's robust locks are
// flocks held by the living owner). A missing file holds nothing.
bool locked_by_someone(const fs::path& file) {
  const int fd = open(file.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
  if (fd < 0) return false;
  const bool held = flock(fd, LOCK_EX | LOCK_NB) != 0 && errno == EWOULDBLOCK;
  close(fd);  // releases the probe's own lock, if it got one
  return held;
}
}  // namespace

std::string shm_family(const std::string& file_name) {
  std::string n = file_name;
  if (starts_with(n, "sem.")) {
    if (!ends_with(n, "_mutex")) return {};
    n = n.substr(4, n.size() - 4 - 6);
  } else if (ends_with(n, "_el") || ends_with(n, "_sl")) {
    n.resize(n.size() - 3);
  }
  const std::string port = "fastrtps_port";
  if (starts_with(n, port)) {
    const std::string digits = n.substr(port.size());
    const bool ok = !digits.empty() && digits.size() <= 5 &&
                    std::all_of(digits.begin(), digits.end(), [](unsigned char c) { return std::isdigit(c) != 0; });
    return ok ? n : std::string();
  }
  const std::string segment = "fastrtps_";
  if (starts_with(n, segment) && file_name.rfind("sem.", 0) != 0) {
    const std::string id = n.substr(segment.size());
    const bool ok = id.size() == 16 &&
                    std::all_of(id.begin(), id.end(), [](unsigned char c) { return std::isdigit(c) || std::islower(c); });
    return ok ? n : std::string();
  }
  return {};
}

std::set<std::string> shm_families_held_by(pid_t pid, const fs::path& shm_dir) {
  std::set<std::string> families;
  const fs::path proc = fs::path("/proc") / std::to_string(pid);
  const auto add = [&](const std::string& target) {
    const std::string family = shm_family(file_in(shm_dir, target));
    if (!family.empty()) families.insert(family);
  };
  std::error_code ec;
  for (const auto& fd : fs::directory_iterator(proc / "fd", ec)) {  // lock files (and segments not yet mapped)
    std::error_code link_ec;
    const fs::path target = fs::read_symlink(fd.path(), link_ec);
    if (!link_ec) add(target.string());
  }
  std::ifstream maps(proc / "maps");  // segments and semaphores: "addr perms offset dev inode   path"
  for (std::string line; std::getline(maps, line);) {
    const auto slash = line.find('/');
    if (slash != std::string::npos) add(line.substr(slash));
  }
  return families;
}

void ShmOwnership::observe(pid_t pid) {
  const auto held = shm_families_held_by(pid, shm_dir_);
  families_.insert(held.begin(), held.end());
}

bool shm_family_in_use(const std::string& family, const fs::path& shm_dir) {
  return locked_by_someone(shm_dir / (family + "_el")) || locked_by_someone(shm_dir / (family + "_sl"));
}

std::vector<fs::path> clean_shared_memory(const std::set<std::string>& families, const fs::path& shm_dir) {
  std::vector<fs::path> removed;
  for (const auto& family : families) {
    if (shm_family(family) != family || shm_family_in_use(family, shm_dir)) continue;
    for (const std::string& name : {family, family + "_el", family + "_sl", "sem." + family + "_mutex"}) {
      std::error_code ec;
      if (fs::remove(shm_dir / name, ec)) removed.push_back(shm_dir / name);
    }
  }
  return removed;
}

}  // namespace railsan::dds
