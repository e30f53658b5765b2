#pragma once
// Real railsan processes for the cross-process tests: start, signal, wait, read their logs, and
// check that nothing of theirs is left in /dev/shm afterwards.
//
// Discovery takes its time on a loaded host (CI: two cores, ctest -j2, seconds at worst), and a
// greedy lockstep run of a few hundred steps can be over in less. A test in which anything must
// see the run (a reader of the test's own, a dashboard, a probe, a rogue's writer that must reach
// the server) therefore starts the robots only once that observer has matched the server: the
// server waits for its robots, so nothing is played before the observer is there. The server's
// --join-timeout (join_timeout()) is scaled like those waits and kept well above them. Most of
// the flaky failures this project's CI has seen were this race.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/inotify.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "dds/domain_probe.h"
#include "dds/shm_cleanup.h"
#include "scratch_dir.h"
#include "time_scale.h"

namespace railsan::test {

inline std::string bin(const std::string& name) { return std::string(RAILSAN_BIN_DIR) + "/" + name; }
// A test server's --join-timeout, in seconds: `seconds`, scaled as the tests' waits are
// (RAILSAN_TEST_TIME_SCALE), so that it stays above the waits that come before the robots start.
inline std::string join_timeout(int seconds = 120) {
  return std::to_string(std::max<long long>(1, static_cast<long long>(seconds * time_scale() + 0.5)));
}
inline std::string default_map() { return std::string(RAILSAN_SOURCE_DATA_DIR) + "/maps/termini/termini.yaml"; }

// A DDS domain for one test, distinct between test programs that CTest may run side by side, and
// not one that a process on this host (a `railsan run` of another test) is using at the moment. It
// is claimed until the test program exits (dds::DomainClaim): a test program started at the same
// moment, or a `railsan run` choosing its own, does not take it before its participants are up.
inline int test_domain(int offset) {
  static std::vector<dds::DomainClaim> claims;
  int d = 100 + (static_cast<int>(getpid()) * 7 + offset) % 120;
  for (int tries = 0; tries < 120; ++tries, d = 100 + (d - 100 + 1) % 120) {
    if (dds::domain_in_use(d)) continue;
    if (auto claim = dds::DomainClaim::try_claim(d)) {
      claims.push_back(std::move(*claim));
      return d;
    }
  }
  return d;
}

class Process {
 public:
  Process(std::vector<std::string> argv, const std::filesystem::path& stdout_file, const std::filesystem::path& stderr_file,
          std::vector<std::string> env = {}) {
    pid_ = fork();
    if (pid_ == 0) {
      setpgid(0, 0);
      const int out = open(stdout_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int err = open(stderr_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(out, STDOUT_FILENO);
      dup2(err, STDERR_FILENO);
      for (auto& kv : env) putenv(kv.data());
      std::vector<char*> args;
      for (auto& a : argv) args.push_back(a.data());
      args.push_back(nullptr);
      execv(args[0], args.data());
      _exit(127);
    }
  }
  ~Process() {
    if (!done_) {
      kill(pid_, SIGKILL);
      wait_for(std::chrono::seconds(5));
    }
  }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  void signal(int sig) const { kill(pid_, sig); }
  // Waits at most `limit` (times RAILSAN_TEST_TIME_SCALE) for the process to end.
  bool wait_for(std::chrono::milliseconds limit) {
    const auto deadline = std::chrono::steady_clock::now() + scaled(limit);
    while (!done_) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        done_ = true;
        status_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        break;
      }
      if (std::chrono::steady_clock::now() >= deadline) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return done_;
  }
  int status() const { return status_; }
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  bool done_ = false;
  int status_ = -1;
};

// Polls until `ready()` or the limit (times RAILSAN_TEST_TIME_SCALE); returns ready().
inline bool eventually(const std::function<bool()>& ready, std::chrono::milliseconds limit) {
  const auto deadline = std::chrono::steady_clock::now() + scaled(limit);
  while (!ready()) {
    if (std::chrono::steady_clock::now() >= deadline) return ready();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

inline bool contains(const std::filesystem::path& file, const std::string& text) {
  return read_file(file).find(text) != std::string::npos;
}

inline std::set<std::string> shm_entries() {
  std::set<std::string> names;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator("/dev/shm", ec)) {
    const std::string n = e.path().filename().string();
    if (n.find("fastrtps") != std::string::npos) names.insert(n);
  }
  return names;
}

// Every process this test program starts carries this variable (children and their children inherit
// it), so the Fast DDS files they hold can be told from those of other DDS software on the host.
inline constexpr const char* kOwnerVariable = "RAILSAN_TEST_OWNER";
inline std::string owner_mark() { return std::string(kOwnerVariable) + "=" + std::to_string(getpid()); }
// Set before main(): every process the program starts, guarded or not, carries the mark.
inline const bool kOwnerMarked = setenv(kOwnerVariable, std::to_string(getpid()).c_str(), 1) == 0;

// Whether process `pid` was started by this test program (or is it): its environment has our mark.
// Whether process `pid` carries this test's mark; nothing while that cannot be told yet. In the
// middle of an exec, /proc/<pid>/exe already names the new program while its environment is still
// empty (the kernel sets it up after the new mm): an answer then would be cached as "not ours".
inline std::optional<bool> started_by_this_test(pid_t pid) {
  if (pid == getpid()) return true;
  const std::string env = read_file("/proc/" + std::to_string(pid) + "/environ");
  if (env.empty()) return std::nullopt;
  const std::string mark = owner_mark();
  for (std::size_t at = 0; at < env.size();) {
    const std::size_t end = env.find('\0', at);
    if (env.compare(at, (end == std::string::npos ? env.size() : end) - at, mark) == 0) return true;
    if (end == std::string::npos) break;
    at = end + 1;
  }
  return false;
}

// Checks that the processes of one test leave nothing in /dev/shm, and only theirs: while the test
// runs, a thread looks at what every process of ours holds there (lock files open, segments mapped;
// dds::ShmOwnership) whenever a file appears in /dev/shm and every 200 ms (a look is ~0.4 ms per
// process: a process that makes a segment and dies within 200 ms may go unseen). At destruction it fails
// the test for each new Fast DDS file of ours that is left, and removes those no live process holds
// (so one failure does not break later runs). Another railsan run or a ROS 2 node beside the test
// makes its own files meanwhile: those are neither reported nor touched.
class ShmGuard {
 public:
  ShmGuard() : before_(shm_entries()) {
    if (!kOwnerMarked) ADD_FAILURE() << "could not set " << kOwnerVariable;
    watcher_ = std::thread([this] { watch(); });
  }
  ~ShmGuard() {
    stop_watching();
    const std::set<std::string> left = leftovers();
    for (const auto& n : left) ADD_FAILURE() << "left in /dev/shm: " << n;
    if (!left.empty()) remove_leftovers();
  }
  ShmGuard(const ShmGuard&) = delete;
  ShmGuard& operator=(const ShmGuard&) = delete;

  // The files of our processes in /dev/shm now that were not there when the guard was made.
  std::set<std::string> leftovers() {
    std::lock_guard<std::mutex> lock(mutex_);
    look();
    std::set<std::string> left;
    for (const auto& n : shm_entries()) {
      if (!before_.count(n) && owned_.families().count(dds::shm_family(n))) left.insert(n);
    }
    return left;
  }
  // What `railsan run` does after a kill: removes the files of ours that no live process holds.
  std::vector<std::filesystem::path> remove_leftovers() {
    std::lock_guard<std::mutex> lock(mutex_);
    look();
    return dds::clean_shared_memory(owned_.families());
  }
  // The families (dds::shm_family) our processes have held so far.
  std::set<std::string> owned() {
    std::lock_guard<std::mutex> lock(mutex_);
    return owned_.families();
  }
  // For failure messages: the process of ours (pid and program) first seen holding `family`.
  std::string seen_in(const std::string& family) {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = seen_in_.find(family);
    return it == seen_in_.end() ? "nobody" : it->second;
  }

 private:
  void look() {  // with mutex_ held
    std::error_code ec;
    std::set<pid_t> alive;
    for (const auto& e : std::filesystem::directory_iterator("/proc", ec)) {
      const std::string name = e.path().filename().string();
      if (name.empty() || name.find_first_not_of("0123456789") != std::string::npos) continue;
      const pid_t pid = static_cast<pid_t>(std::stol(name));
      alive.insert(pid);
      // /proc/<pid>/environ is the environment the process was exec'd with: a child between fork
      // and exec shows this program's initial one, without the mark. So decide again after an exec.
      std::error_code link_ec;
      const std::string exe = std::filesystem::read_symlink(e.path() / "exe", link_ec).string();
      auto known = ours_.find(pid);
      if (known == ours_.end() || known->second.first != exe) {
        const std::optional<bool> mine = started_by_this_test(pid);
        if (!mine) continue;  // asked again at the next look
        known = ours_.insert_or_assign(pid, std::make_pair(exe, *mine)).first;
      }
      if (!known->second.second) continue;
      // A process of ours may exec another program before its files are read (`env -u MARK prog`
      // runs foreign code in the same pid): what it holds counts only if it is still the program
      // that was judged ours. Otherwise it is judged again at the next look.
      const auto held = dds::shm_families_held_by(pid);
      if (std::filesystem::read_symlink(e.path() / "exe", link_ec).string() == exe) {
        owned_.add(held);
        for (const auto& f : held) seen_in_.emplace(f, std::to_string(pid) + " " + exe);
      }
    }
    for (auto it = ours_.begin(); it != ours_.end();) it = alive.count(it->first) ? std::next(it) : ours_.erase(it);
  }
  void watch() {
    const int events = inotify_init1(IN_NONBLOCK | IN_CLOEXEC);
    if (events >= 0) inotify_add_watch(events, "/dev/shm", IN_CREATE);
    while (!stop_) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        look();
      }
      pollfd p{events, POLLIN, 0};
      if (events >= 0 && ::poll(&p, 1, 200) > 0) {
        char buf[4096];
        while (read(events, buf, sizeof buf) > 0) {
        }
      } else if (events < 0) {
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
      }
    }
    if (events >= 0) close(events);
  }
  void stop_watching() {
    stop_ = true;
    if (watcher_.joinable()) watcher_.join();
  }

  std::set<std::string> before_;
  std::mutex mutex_;            // ours_ and owned_: the watcher and the test both look
  std::map<pid_t, std::pair<std::string, bool>> ours_;  // the pids in /proc: their program, started by this test or not
  dds::ShmOwnership owned_;
  std::map<std::string, std::string> seen_in_;  // family -> "pid program" of its first sighting
  std::atomic<bool> stop_{false};
  std::thread watcher_;
};

}  // namespace railsan::test
