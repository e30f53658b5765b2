#include "plot_script.h"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

namespace railsan::cli::plot {
namespace fs = std::filesystem;

namespace {

constexpr int kExecFailed = 127;

struct Outcome {
  int status = -1;      // the exit status, or 128 + the signal
  std::string stderr_;  // what the script said
};

// Runs argv[0] (searched on PATH) with stdout discarded and stderr captured.
Outcome run_capturing_stderr(const std::vector<std::string>& argv) {
  int pipe_fd[2];
  if (pipe(pipe_fd) != 0) throw std::runtime_error(fmt::format("cannot make a pipe: {}", std::strerror(errno)));
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(fmt::format("cannot fork: {}", std::strerror(errno)));
  if (pid == 0) {
    close(pipe_fd[0]);
    dup2(pipe_fd[1], STDERR_FILENO);
    const int null = open("/dev/null", O_RDWR);
    dup2(null, STDIN_FILENO);
    dup2(null, STDOUT_FILENO);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execvp(args[0], args.data());
    const std::string why = fmt::format("cannot start {}: {}\n", argv[0], std::strerror(errno));
    (void)!write(STDERR_FILENO, why.data(), why.size());
    _exit(kExecFailed);
  }
  close(pipe_fd[1]);
  Outcome out;
  char buf[4096];
  for (ssize_t n; (n = read(pipe_fd[0], buf, sizeof buf)) != 0;) {
    if (n > 0) out.stderr_.append(buf, static_cast<std::size_t>(n));
    else if (errno != EINTR) break;
  }
  close(pipe_fd[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  out.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return out;
}

// The script's last line (its error message), without the trailing line end.
std::string last_line(const std::string& text) {
  std::string t = text;
  while (!t.empty() && (t.back() == '\n' || t.back() == '\r')) t.pop_back();
  const auto nl = t.rfind('\n');
  return nl == std::string::npos ? t : t.substr(nl + 1);
}

}  // namespace

Backend backend_from_env() {
  const char* v = std::getenv("RAILSAN_PLOT");
  const std::string value = v ? v : "";
  if (value.empty() || value == "auto") return Backend::automatic;
  if (value == "opencv") return Backend::opencv;
  if (value == "matplotlib") return Backend::matplotlib;
  throw std::invalid_argument(fmt::format("RAILSAN_PLOT={}: expected auto, opencv or matplotlib", value));
}

fs::path script_path() {
  if (const char* v = std::getenv("RAILSAN_PLOT_SCRIPT"); v && *v) return v;
  std::error_code ec;
  const fs::path bin_dir = fs::read_symlink("/proc/self/exe", ec).parent_path();
  const fs::path installed = bin_dir.parent_path() / "share" / "railsan" / "railsan_plot.py";
  if (!ec && fs::exists(installed, ec)) return installed;
  return fs::path(RAILSAN_SOURCE_DATA_DIR) / "tools" / "plot" / "railsan_plot.py";
}

std::string python() {
  if (const char* v = std::getenv("RAILSAN_PLOT_PYTHON"); v && *v) return v;
  std::error_code ec;
  return fs::exists("/usr/bin/python3", ec) ? "/usr/bin/python3" : "python3";
}

bool drawn_by_matplotlib(const std::vector<std::string>& args, const std::string& what) {
  const Backend backend = backend_from_env();
  if (backend == Backend::opencv) return false;
  const fs::path script = script_path();
  std::string problem;
  std::error_code ec;
  if (!fs::exists(script, ec)) {
    problem = fmt::format("{}: no such file", script.string());
  } else {
    std::vector<std::string> argv{python(), script.string()};
    argv.insert(argv.end(), args.begin(), args.end());
    const Outcome o = run_capturing_stderr(argv);
    if (o.status == 0) return true;
    problem = last_line(o.stderr_);
    if (problem.empty()) problem = fmt::format("{} exited with status {}", script.filename().string(), o.status);
  }
  if (backend == Backend::matplotlib) throw std::runtime_error(fmt::format("{} (RAILSAN_PLOT=matplotlib): {}", what, problem));
  spdlog::warn("{}: drawn with OpenCV instead of matplotlib: {}", what, problem);
  return false;
}

}  // namespace railsan::cli::plot
