#pragma once
// Real railsan processes for the cross-process tests: start, signal, wait, read their logs, and
// check that nothing is left in /dev/shm afterwards.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <functional>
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
inline std::string default_map() { return std::string(RAILSAN_SOURCE_DATA_DIR) + "/maps/termini/termini.yaml"; }

// A DDS domain for one test, distinct between test programs that CTest may run side by side, and
// not one that a process on this host (a `railsan run` of another test) is using at the moment.
inline int test_domain(int offset) {
  int d = 100 + (static_cast<int>(getpid()) * 7 + offset) % 120;
  for (int tries = 0; tries < 120 && dds::domain_in_use(d); ++tries) d = 100 + (d - 100 + 1) % 120;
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

// Records /dev/shm at construction; at destruction, fails the test for every new Fast DDS segment
// and removes what no live process holds (so one failure does not break later runs).
class ShmGuard {
 public:
  ShmGuard() : before_(shm_entries()) {}
  ~ShmGuard() {
    std::set<std::string> left;
    for (const auto& n : shm_entries())
      if (!before_.count(n)) left.insert(n);
    for (const auto& n : left) ADD_FAILURE() << "left in /dev/shm: " << n;
    if (!left.empty()) dds::clean_shared_memory();
  }
  ShmGuard(const ShmGuard&) = delete;
  ShmGuard& operator=(const ShmGuard&) = delete;

 private:
  std::set<std::string> before_;
};

}  // namespace railsan::test
