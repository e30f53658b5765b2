#pragma once
// The Fast DDS files in /dev/shm: whose they are, and removing the ones a killed process of ours left.
//
// Fast DDS 2.9 names them so (src/cpp/rtps/transport/shared_mem/SharedMemGlobal.hpp):
//   fastrtps_<16 hex>            a participant's data segment, created by that process;
//   fastrtps_<16 hex>_el         its lock, held (flock, exclusive) by that process while it lives;
//   fastrtps_port<N>             a port: the queue of a listener on port N (7400 + 250 d + ...: one domain d);
//   fastrtps_port<N>_el / _sl    held by its unicast listener (exclusive) or by every multicast listener (shared);
//   sem.fastrtps_port<N>_mutex   the port's named semaphore.
// Nothing in these names says which process or run made them, and other Fast DDS software on the
// host (another railsan run, a ROS 2 node) makes the same kinds of files beside ours. So ownership
// is observed while our processes live: the lock files they hold open and the segments they map.
#include <sys/types.h>

#include <filesystem>
#include <set>
#include <string>
#include <vector>

namespace railsan::dds {

// The family a file in /dev/shm belongs to, i.e. the files that live and die together:
// "fastrtps_port7410" for fastrtps_port7410, its _el, its _sl and sem.fastrtps_port7410_mutex;
// "fastrtps_0123456789abcdef" for that segment and its _el. Empty for a file that is not Fast DDS's.
std::string shm_family(const std::string& file_name);

// The families of the Fast DDS files in `shm_dir` that process `pid` holds right now: lock files it
// has open, segments and semaphores it maps. Empty if the process is gone.
std::set<std::string> shm_families_held_by(pid_t pid, const std::filesystem::path& shm_dir = "/dev/shm");

// What a set of processes held, gathered while they run (observe each of them now and then; a
// segment lives as long as its process, so any look during its life finds it). A family comes in by
// name: a port family stays ours when a writer of ours creates that port again after its listener died.
class ShmOwnership {
 public:
  explicit ShmOwnership(std::filesystem::path shm_dir = "/dev/shm") : shm_dir_(std::move(shm_dir)) {}
  void observe(pid_t pid);
  // What a look elsewhere found one process of the set to hold (shm_families_held_by).
  void add(const std::set<std::string>& held) { families_.insert(held.begin(), held.end()); }
  const std::set<std::string>& families() const { return families_; }

 private:
  std::filesystem::path shm_dir_;
  std::set<std::string> families_;
};

// True if a live process holds a lock file of `family` (its _el or _sl) in `shm_dir`.
bool shm_family_in_use(const std::string& family, const std::filesystem::path& shm_dir = "/dev/shm");

// Removes the files of each of `families` that no live process holds any more (shm_family_in_use is
// false): what killed processes of ours left. A family of ours that is still in use, and every file
// of anyone else, is left alone. Returns what it removed.
std::vector<std::filesystem::path> clean_shared_memory(const std::set<std::string>& families,
                                                       const std::filesystem::path& shm_dir = "/dev/shm");

}  // namespace railsan::dds
