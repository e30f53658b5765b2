#include "launcher.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <random>
#include <sstream>
#include <thread>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "commands.h"
#include "dds/domain_probe.h"
#include "dds/security.h"
#include "dds/shm_cleanup.h"

namespace railsan::cli {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

fs::path own_bin_dir() { return fs::read_symlink("/proc/self/exe").parent_path(); }

// One child process: its own process group (Ctrl-C reaches only the launcher, which forwards it)
// and a parent-death signal (if the launcher dies, so do its children).
class Child {
 public:
  Child(std::string name, const std::vector<std::string>& argv, const std::vector<std::string>& env,
        const fs::path& stderr_file, int stdout_fd)
      : name_(std::move(name)) {
    const pid_t parent = getpid();
    pid_ = fork();
    if (pid_ < 0) throw std::runtime_error("cannot fork " + name_);
    if (pid_ == 0) {
      setpgid(0, 0);
      prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (getppid() != parent) _exit(127);
      const int err = open(stderr_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (err >= 0) dup2(err, STDERR_FILENO);
      const int null = open("/dev/null", O_RDWR);
      dup2(null, STDIN_FILENO);
      dup2(stdout_fd >= 0 ? stdout_fd : null, STDOUT_FILENO);
      for (const auto& kv : env) putenv(const_cast<char*>(kv.c_str()));
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      execv(args[0], args.data());
      std::fprintf(stderr, "cannot start %s\n", args[0]);
      _exit(127);
    }
  }
  // Reaps the child if it has ended; returns true once it has.
  bool poll() {
    if (done_) return true;
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      done_ = true;
      signalled_ = WIFSIGNALED(status);
      status_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    return done_;
  }
  bool wait_for(std::chrono::milliseconds limit) {
    const auto deadline = Clock::now() + limit;
    while (!poll() && Clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    return done_;
  }
  void signal(int sig) {
    if (!done_) kill(pid_, sig);
  }
  // Asks the child to stop, then insists.
  void stop(std::chrono::milliseconds grace) {
    signal(SIGTERM);
    if (!wait_for(grace)) {
      spdlog::warn("run: {} did not stop within {} ms; killing it", name_, grace.count());
      signal(SIGKILL);
      wait_for(std::chrono::milliseconds(2000));
      signalled_ = true;
    }
  }
  int status() const { return status_; }
  bool signalled() const { return signalled_; }
  const std::string& name() const { return name_; }
  pid_t pid() const { return pid_; }

 private:
  std::string name_;
  pid_t pid_ = -1;
  bool done_ = false;
  bool signalled_ = false;
  int status_ = -1;
};

std::string tail_of(const fs::path& file, int lines) {
  std::ifstream in(file);
  std::vector<std::string> all;
  for (std::string l; std::getline(in, l);) all.push_back(l);
  std::string out;
  for (std::size_t i = all.size() > static_cast<std::size_t>(lines) ? all.size() - lines : 0; i < all.size(); ++i) {
    out += "  " + all[i] + "\n";
  }
  return out;
}

// Copies the Discovery Server profile with the port this run's discovery server listens on.
fs::path discovery_profile(const fs::path& logs, int port) {
  std::ifstream in(fs::path(data_dir()) / "deploy" / "fastdds" / "discovery-server.xml");
  if (!in) throw std::runtime_error("cannot read deploy/fastdds/discovery-server.xml");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string xml = ss.str();
  const std::string from = "<port>11811</port>";
  const auto at = xml.find(from);
  if (at == std::string::npos) throw std::runtime_error("deploy/fastdds/discovery-server.xml has no <port>11811</port>");
  xml.replace(at, from.size(), fmt::format("<port>{}</port>", port));
  const fs::path out = logs / "discovery-server.xml";
  std::ofstream(out) << xml;
  return out;
}

// The last line railsan-wifi logged as an error, without its level, for the console: why it ended.
std::string last_wifi_error(const fs::path& log) {
  std::ifstream in(log);
  std::string last, line;
  while (std::getline(in, line)) {
    if (line.rfind("[error] ", 0) == 0) last = line.substr(8);
  }
  return last.empty() ? "see " + log.string() : last;
}


// Every identity the run needs, checked before anything starts (a fleet larger than the PKI, a
// tampered file), with the file named.
void check_security(const LaunchOptions& opt) {
  if (opt.dds.security_dir.empty()) return;
  if (opt.dds.transport == Transport::discovery) {
    throw std::invalid_argument("--security runs over shm or udp; the Discovery Server (--transport discovery) has no "
                                "identity of its own");
  }
  dds::check_security_files({opt.dds.security_dir, "server"});
  if (opt.server.crowd == server::CrowdKind::wifi) dds::check_security_files({opt.dds.security_dir, "wifi"});
  if (opt.dashboard_port >= 0) dds::check_security_files({opt.dds.security_dir, "dashboard"});
  for (int k = 0; k < opt.robots; ++k) dds::check_security_files({opt.dds.security_dir, dds::agent_identity(static_cast<unsigned>(k))});
}

// Unless told, a domain nobody on this host is using, claimed for the run (two runs on one domain
// would mix); the claim is held until the run ends. A domain given is used as it is (unclaimed).
dds::DomainClaim choose_domain(const LaunchOptions& opt) {
  if (opt.dds.domain < 0) {
    std::mt19937 pick(std::random_device{}());
    return dds::claim_free_domain(pick);
  }
  if (dds::domain_in_use(opt.dds.domain)) {
    spdlog::warn("run: DDS domain {} is already in use on this host; if another railsan run is on it, the two will mix "
                 "(leave --domain out to get a free one)",
                 opt.dds.domain);
  }
  return dds::DomainClaim::unheld(opt.dds.domain);
}

// A child's command line: its program, its options, the run's log level.
std::vector<std::string> command_line(const fs::path& program, std::vector<std::string> options, const std::string& level) {
  options.insert(options.begin(), program.string());
  options.insert(options.end(), {"--log-level", level});
  return options;
}

// One word of a command line as a POSIX shell reads it back: quoted when it holds anything but
// letters, digits and _ . / = : , + - @ %.
std::string shell_word(const std::string& word) {
  const bool plain = !word.empty() && word.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                                             "0123456789_./=:,+-@%") == std::string::npos;
  if (plain) return word;
  std::string quoted = "'";
  for (char c : word) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

// Every process of one run, started in the order they need each other, and what the launcher
// learns about them while they run. Each command line, with the environment the launcher adds,
// is one line of logs/commands.txt: what every process was started with, to start it again by hand.
class Fleet {
 public:
  Fleet(const LaunchOptions& opt, fs::path logs) : opt_(opt), logs_(std::move(logs)), commands_(logs_ / "commands.txt") {}

  // The Fast DDS profile of the transport, for every child; for discovery, the Discovery Server.
  void start_transport(int domain) {
    const std::string transport(to_string(opt_.dds.transport));
    if (opt_.dds.transport != Transport::discovery) {
      env_.push_back("FASTRTPS_DEFAULT_PROFILES_FILE=" +
                     (fs::path(data_dir()) / "deploy" / "fastdds" / (transport + ".xml")).string());
      return;
    }
    const int port = 11811 + domain;
    env_.push_back("FASTRTPS_DEFAULT_PROFILES_FILE=" + discovery_profile(logs_, port).string());
    discovery_.emplace("discovery server",
                       recorded({"/usr/bin/fast-discovery-server", "-i", "0", "-l", "127.0.0.1", "-p", std::to_string(port)}, {}),
                       std::vector<std::string>{}, logs_ / "discovery-server.log", -1);
  }

  // railsan-wifi first: the server waits for its first update before the first episode. It stays on
  // the domain after its last update (a long --linger-s) until the run ends and it is told to stop.
  void start_processes(const fs::path& bin, int domain, int progress_fd) {
    if (opt_.server.crowd == server::CrowdKind::wifi) {
      wifi_.emplace("railsan-wifi",
                    recorded(command_line(bin / "railsan-wifi", wifi_options_for(opt_, domain).to_argv(), opt_.log_level)),
                    env_, logs_ / "wifi.log", -1);
    }
    server_.emplace("railsan-server",
                    recorded(command_line(bin / "railsan-server", server_options_for(opt_, domain).to_argv(), opt_.log_level)),
                    env_, logs_ / "server.log", progress_fd);
    agents_.reserve(static_cast<std::size_t>(opt_.robots));
    for (int k = 0; k < opt_.robots; ++k) {
      agents_.emplace_back(
          fmt::format("railsan-agent {}", k),
          recorded(command_line(bin / "railsan-agent", agent_options_for(opt_, k, domain).to_argv(), opt_.log_level)), env_,
          logs_ / fmt::format("agent-{}.log", k), -1);
    }
    reported_.assign(agents_.size(), false);
    // The dashboard prints its URL on the launcher's stdout itself (with the port it got for 0).
    if (opt_.dashboard_port >= 0) {
      dashboard_.emplace("railsan-dashboard",
                         recorded(command_line(bin / "railsan-dashboard", dashboard_options_for(opt_, domain).to_argv(),
                                               opt_.log_level)),
                         env_, logs_ / "dashboard.log", STDOUT_FILENO);
    }
  }

  // Reads progress lines from `progress_fd` until the server ends; forwards a stop request once.
  void watch(int progress_fd, const std::atomic<bool>& stop, const std::function<void(const LaunchProgress&)>& on_progress) {
    std::string pending;
    pollfd pfd{progress_fd, POLLIN, 0};
    // A look is ~0.4 ms per process (its maps), and this loop turns at every progress line: look every
    // 100 ms while the processes start and make their segments (5 s), then every 2 s (a writer may
    // create the port of a listener that has gone).
    const auto started = Clock::now();
    auto next_look = started;
    while (!server_->poll()) {
      if (Clock::now() >= next_look) {
        observe_shm();
        next_look = Clock::now() + (Clock::now() - started < std::chrono::seconds(5) ? std::chrono::milliseconds(100)
                                                                                     : std::chrono::milliseconds(2000));
      }
      if (stop && !forwarded_) {
        spdlog::warn("run: stopping: asking the server to finish the current step");
        stop_server();
      }
      check_wifi();
      if (::poll(&pfd, 1, 100) > 0) {
        char buf[4096];
        const ssize_t n = read(progress_fd, buf, sizeof buf);
        if (n > 0) {
          pending.append(buf, static_cast<std::size_t>(n));
          for (std::size_t nl; (nl = pending.find('\n')) != std::string::npos;) {
            LaunchProgress p;
            if (parse_progress_line(pending.substr(0, nl), p) && on_progress) on_progress(p);
            pending.erase(0, nl + 1);
          }
        }
      }
      check_agents();
    }
  }

  // After the server: stops the others, removes what a killed process left, and returns the run's
  // exit status.
  int finish() {
    // The agents leave on the server's RUN_END; give them a moment, then insist.
    bool any_killed = server_->signalled();
    for (auto& a : agents_) {
      if (!a.wait_for(std::chrono::milliseconds(3000))) a.stop(std::chrono::milliseconds(3000));
      any_killed = any_killed || a.signalled();
    }
    if (wifi_) any_killed = stop_wifi() || any_killed;
    if (dashboard_) {
      dashboard_->signal(SIGINT);
      if (!dashboard_->wait_for(std::chrono::milliseconds(3000))) dashboard_->stop(std::chrono::milliseconds(2000));
      any_killed = any_killed || dashboard_->signalled();
    }
    if (discovery_) {
      discovery_->signal(SIGINT);  // its graceful shutdown
      if (!discovery_->wait_for(std::chrono::milliseconds(3000))) discovery_->stop(std::chrono::milliseconds(2000));
      any_killed = true;  // even a graceful discovery server leaves its shared-memory port files
    }
    // A process killed before it could remove its shared-memory segments leaves them in /dev/shm;
    // so does a graceful one, when a peer still sending to it re-creates its port after it left
    // (seen in a run ended at once by a failing railsan-wifi). Every family a child held and no
    // live process holds now is removed; any_killed only says which case it was.
    for (const auto& p : dds::clean_shared_memory(shm_owned_.families())) {
      spdlog::debug("run: removed {}{}", p.string(), any_killed ? "" : " (no process was killed)");
    }
    if (all_agents_failed_) return 1;
    const int status = server_->status();
    if (status != 0 && status != 130) {
      spdlog::error("run: railsan-server failed (status {}); the end of {}:\n{}", status, (logs_ / "server.log").string(),
                    tail_of(logs_ / "server.log", 12));
    }
    if (wifi_failed_ && (status == 0 || status == 130)) return 1;
    return status;
  }

 private:
  // Writes a command line to logs/commands.txt and returns it.
  std::vector<std::string> recorded(std::vector<std::string> argv) { return recorded(std::move(argv), env_); }
  std::vector<std::string> recorded(std::vector<std::string> argv, const std::vector<std::string>& env) {
    std::string line;
    for (const auto& word : env) line += shell_word(word) + " ";
    for (const auto& word : argv) line += shell_word(word) + " ";
    line.pop_back();
    commands_ << line << std::endl;
    return argv;
  }

  void stop_server() {
    server_->signal(SIGINT);
    forwarded_ = true;
  }

  // What the children hold in /dev/shm, looked at while they live: after a kill only that is removed,
  // never the segments of another run or of other DDS software on the host.
  void observe_shm() {
    const auto observe = [this](Child& c) {
      if (!c.poll()) shm_owned_.observe(c.pid());  // not reaped yet: the pid is still this child's
    };
    observe(*server_);
    for (auto& a : agents_) observe(a);
    if (wifi_) observe(*wifi_);
    if (dashboard_) observe(*dashboard_);
    if (discovery_) observe(*discovery_);
  }

  // railsan-wifi stays on the domain until the run ends: ending before means its recording (or
  // crowd) gave nothing to fold, and the server would wait for a first update in vain.
  void check_wifi() {
    if (!wifi_ || wifi_failed_ || !wifi_->poll()) return;
    wifi_failed_ = true;
    spdlog::error("run: railsan-wifi ended (status {}) before the run: {}", wifi_->status(), last_wifi_error(logs_ / "wifi.log"));
    if (!forwarded_) stop_server();
  }

  void check_agents() {
    std::size_t failed = 0;
    for (std::size_t k = 0; k < agents_.size(); ++k) {
      // Agents leave with status 0 once the server announces the end of the run; anything else is news.
      if (!reported_[k] && agents_[k].poll()) {
        reported_[k] = true;
        if (agents_[k].status() != 0) {
          spdlog::warn("run: {} ended with status {}; see {}", agents_[k].name(), agents_[k].status(),
                       (logs_ / fmt::format("agent-{}.log", k)).string());
        }
      }
      failed += reported_[k] && agents_[k].status() != 0;
    }
    // Every agent failed: the server would only wait for its join timeout. Stop it now.
    if (!agents_.empty() && failed == agents_.size() && !forwarded_) {
      spdlog::error("run: every railsan-agent failed; stopping the server (the end of {}:\n{})",
                    (logs_ / "agent-0.log").string(), tail_of(logs_ / "agent-0.log", 5));
      stop_server();
      all_agents_failed_ = true;
    }
  }

  // Returns whether it had to be killed.
  bool stop_wifi() {
    // SIGINT: its graceful stop (it has written its report if it got to the end of its input).
    wifi_->signal(SIGINT);
    if (!wifi_->wait_for(std::chrono::milliseconds(5000))) wifi_->stop(std::chrono::milliseconds(3000));
    if (!wifi_failed_ && wifi_->status() != 0 && wifi_->status() != 130) {
      spdlog::warn("run: railsan-wifi ended with status {}; see {}:\n{}", wifi_->status(), (logs_ / "wifi.log").string(),
                   tail_of(logs_ / "wifi.log", 5));
    }
    const fs::path report = fs::path(opt_.server.out) / "wifi.json";
    if (!wifi_failed_ && !fs::exists(report)) {
      spdlog::error("run: railsan-wifi left no {} (its record accounting); see {}", report.string(),
                    (logs_ / "wifi.log").string());
      wifi_failed_ = true;
    }
    return wifi_->signalled();
  }

  const LaunchOptions& opt_;
  const fs::path logs_;
  std::ofstream commands_;
  std::vector<std::string> env_;
  std::optional<Child> discovery_, wifi_, server_, dashboard_;
  std::vector<Child> agents_;
  std::vector<bool> reported_;
  dds::ShmOwnership shm_owned_;
  bool forwarded_ = false;
  bool all_agents_failed_ = false;
  bool wifi_failed_ = false;
};

}  // namespace

bool parse_progress_line(const std::string& line, LaunchProgress& p) {
  std::istringstream in(line);
  std::string word;
  LaunchProgress v;
  if (!(in >> word) || word != "progress") return false;
  if (!(in >> v.episode >> v.episodes >> v.step >> v.max_steps >> v.clean_fraction >> v.total_reward)) return false;
  p = v;
  return true;
}


int launch_distributed(const LaunchOptions& opt, const std::atomic<bool>& stop,
                       const std::function<void(const LaunchProgress&)>& on_progress) {
  const fs::path logs = fs::path(opt.server.out) / "logs";
  std::error_code ec;
  fs::create_directories(logs, ec);
  if (ec) throw std::runtime_error(fmt::format("{}: cannot create folder ({})", logs.string(), ec.message()));
  check_security(opt);
  const dds::DomainClaim claim = choose_domain(opt);
  const int domain = claim.domain();
  Fleet fleet(opt, logs);
  fleet.start_transport(domain);

  int pipe_fds[2];
  if (pipe(pipe_fds) != 0) throw std::runtime_error("cannot create a pipe");
  spdlog::info("run: railsan-server{} and {} railsan-agent process(es) on DDS domain {} ({} transport); logs in {}",
               opt.server.crowd == server::CrowdKind::wifi ? ", railsan-wifi" : "", opt.robots, domain,
               to_string(opt.dds.transport), logs.string());
  fleet.start_processes(own_bin_dir(), domain, pipe_fds[1]);
  close(pipe_fds[1]);
  fleet.watch(pipe_fds[0], stop, on_progress);
  close(pipe_fds[0]);
  return fleet.finish();
}

}  // namespace railsan::cli
