#pragma once
// What every railsan binary does at start: one OpenCV thread (a run shares two cores among many
// processes, and it keeps results repeatable), freed memory kept by the allocator, levelled logs
// on stderr, a --log-level option, and SIGINT/SIGTERM turned into a stop request.
#include <atomic>
#include <chrono>
#include <filesystem>
#include <string>
#include <string_view>

namespace CLI {
class App;
}  // CLI11's header costs seconds per translation unit; the servers' cores include this one

namespace railsan::app {

void init_process(const std::string& logger_name);

// Tells glibc's allocator to keep freed memory instead of handing it back to the kernel at once
// (blocks up to 32 MiB from the heap, not mmap; the heap trimmed only past 1 GiB free at its top).
// A learner allocates and frees the same activations and gradients at every training step; handed
// back, each fresh page costs a fault when touched again, which on these VMs took a quarter of a
// learning agent's CPU time (bench/train_throughput.sh, docs/learning.md). Results are unchanged:
// only where memory comes from. init_process calls it; RAILSAN_KEEP_FREED_MEMORY=0 in the
// environment leaves glibc's defaults. Returns whether the settings were applied.
bool keep_freed_memory();

// Adds --log-level to `app`; the level is applied as soon as the command line is parsed.
void add_log_level_option(CLI::App& app);

// The level in force, spelled as --log-level takes it (to pass on to child processes).
std::string log_level_name();

// Installs the SIGINT/SIGTERM handlers; the flag turns true on either.
const std::atomic<bool>& stop_requested();

// A file a process rewrites at least once a second while it is healthy (its main loop runs): one
// line "<unix seconds> <pid> <status>". Container health checks (`railsan health FILE`) read its
// age. An empty path makes every call a no-op. Writes go to a temporary file and are renamed.
class Heartbeat {
 public:
  explicit Heartbeat(std::filesystem::path file) : file_(std::move(file)) {}
  // Writes when a second has passed since the last write (or always, with force).
  void beat(std::string_view status, bool force = false);

 private:
  std::filesystem::path file_;
  std::chrono::steady_clock::time_point last_{};
};

// After a process has done and saved everything, its teardown must not hang it: if the process has
// not exited `limit` after this call, a watchdog thread ends it with `status` (and says so on
// stderr). Fast DDS 2.9 can deadlock deleting a secure participant (SecurityManager::remove_writer
// against a liveliness timer, seen with 9 participants).
void exit_within(std::chrono::seconds limit, int status);

// What `railsan health` checks: the heartbeat file exists, is at most max_age_s old, and its
// process (the pid it names) is alive. Returns an empty string when healthy, else why not.
std::string heartbeat_problem(const std::filesystem::path& file, double max_age_s);

}  // namespace railsan::app

