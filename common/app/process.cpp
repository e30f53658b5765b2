#include "app/process.h"

#include <signal.h>
#include <unistd.h>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>
#include <thread>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <opencv2/core.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

namespace railsan::app {
namespace {
std::atomic<bool> g_stop{false};
extern "C" void on_stop_signal(int) { g_stop.store(true); }
}  // namespace

bool keep_freed_memory() {
  const char* setting = std::getenv("RAILSAN_KEEP_FREED_MEMORY");
  if (setting != nullptr && std::string_view(setting) == "0") return false;
#if defined(__GLIBC__)
  // 32 MiB is the largest mmap threshold glibc takes on 64-bit; setting it also stops glibc from
  // moving the threshold itself.
  return mallopt(M_MMAP_THRESHOLD, 32 << 20) == 1 && mallopt(M_TRIM_THRESHOLD, 1 << 30) == 1;
#else
  return false;
#endif
}

void init_process(const std::string& logger_name) {
  cv::setNumThreads(1);
  keep_freed_memory();
  spdlog::set_default_logger(spdlog::stderr_color_mt(logger_name));
  spdlog::set_pattern("%^[%l]%$ %v");
#if defined(__x86_64__) && defined(__AVX2__)
  // Built for x86-64-v3 (CMake RAILSAN_CPU): say so plainly instead of dying of SIGILL later.
  __builtin_cpu_init();
  if (!__builtin_cpu_supports("avx2") || !__builtin_cpu_supports("fma")) {
    spdlog::error("{}: this build needs a CPU with AVX2 and FMA (x86-64-v3), and this one has not; rebuild with "
                  "cmake -DRAILSAN_CPU=x86-64", logger_name);
    std::exit(2);
  }
#endif
}

void add_log_level_option(CLI::App& app) {
  auto level = std::make_shared<std::string>("info");
  app.add_option("--log-level", *level, "trace, debug, info, warn, error or off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))
      ->capture_default_str();
  app.parse_complete_callback([level] { spdlog::set_level(spdlog::level::from_str(*level)); });
}

std::string log_level_name() {
  const auto level = spdlog::get_level();
  return level == spdlog::level::warn ? "warn" : std::string(spdlog::level::to_string_view(level).data());
}

const std::atomic<bool>& stop_requested() {
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  return g_stop;
}

void Heartbeat::beat(std::string_view status, bool force) {
  if (file_.empty()) return;
  const auto now = std::chrono::steady_clock::now();
  if (!force && now - last_ < std::chrono::seconds(1)) return;
  last_ = now;
  const auto unix_s = std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch());
  const std::filesystem::path tmp = file_.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << unix_s.count() << ' ' << getpid() << ' ' << status << '\n';
    if (!out) {
      spdlog::warn("cannot write the heartbeat file {}", tmp.string());
      return;
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file_, ec);
  if (ec) spdlog::warn("cannot write the heartbeat file {} ({})", file_.string(), ec.message());
}

std::string heartbeat_problem(const std::filesystem::path& file, double max_age_s) {
  std::ifstream in(file);
  long long unix_s = 0;
  long pid = 0;
  if (!in) return fmt::format("{}: no heartbeat file (the process has not started its main loop)", file.string());
  if (!(in >> unix_s >> pid) || pid <= 0) return fmt::format("{}: not a heartbeat file", file.string());
  const auto now = std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch());
  const double age = static_cast<double>(now.count() - unix_s);
  if (age > max_age_s) return fmt::format("{}: the last heartbeat is {:.0f} s old (more than {} s)", file.string(), age, max_age_s);
  if (kill(static_cast<pid_t>(pid), 0) != 0 && errno != EPERM) return fmt::format("{}: process {} is gone", file.string(), pid);
  return {};
}

}  // namespace railsan::app


namespace railsan::app {

void exit_within(std::chrono::seconds limit, int status) {
  std::thread([limit, status] {
    std::this_thread::sleep_for(limit);
    // Logs are flushed line by line to stderr; write(2) needs no lock a hung thread may hold.
    const std::string line = fmt::format("[warning] shutdown took over {} s (a Fast DDS teardown hang); exiting with {}\n",
                                         limit.count(), status);
    [[maybe_unused]] const ssize_t n = ::write(STDERR_FILENO, line.data(), line.size());
    ::_exit(status);
  }).detach();
}

}  // namespace railsan::app
