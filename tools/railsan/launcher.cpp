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

// railsan-wifi's command line for a run: a replay or the simulated crowd, on the run's domain, with
// its report in the run folder.
std::vector<std::string> wifi_args(const fs::path& bin, const LaunchOptions& opt, int domain) {
  const WifiSource& w = opt.wifi;
  std::vector<std::string> args{(bin / "railsan-wifi").string()};
  if (w.recording.empty()) {
    args.insert(args.end(), {"simulate", "--from-h", fmt::format("{}", w.from_h), "--to-h", fmt::format("{}", w.to_h),
                             "--scale", fmt::format("{}", w.scale), "--seed", std::to_string(opt.seed)});
  } else {
    args.insert(args.end(), {"replay", w.recording});
  }
  args.insert(args.end(), {"--map", opt.map_path, "--domain", std::to_string(domain), "--speed", fmt::format("{}", w.speed),
                           "--update-s", fmt::format("{}", w.update_s), "--linger-s", "86400", "--report",
                           (fs::path(opt.out) / "wifi.json").string(), "--log-level", opt.log_level});
  if (!w.station.empty()) args.insert(args.end(), {"--station", w.station});
  if (!opt.security_dir.empty()) args.insert(args.end(), {"--security", opt.security_dir});
  return args;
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
  const fs::path bin = own_bin_dir();
  const fs::path out = opt.out;
  const fs::path logs = out / "logs";
  std::error_code ec;
  fs::create_directories(logs, ec);
  if (ec) throw std::runtime_error(fmt::format("{}: cannot create folder ({})", logs.string(), ec.message()));

  if (!opt.security_dir.empty()) {
    // Every identity the run needs, checked before anything starts (a fleet larger than the PKI, a
    // tampered file), with the file named.
    if (opt.transport == "discovery") {
      throw std::invalid_argument("--security runs over shm or udp; the Discovery Server (--transport discovery) has no "
                                  "identity of its own");
    }
    dds::check_security_files({opt.security_dir, "server"});
    if (opt.crowd == "wifi") dds::check_security_files({opt.security_dir, "wifi"});
    for (int k = 0; k < opt.robots; ++k) dds::check_security_files({opt.security_dir, dds::agent_identity(static_cast<unsigned>(k))});
  }
  // Unless told, a domain nobody on this host is using: two runs on one domain would mix.
  std::mt19937 pick(std::random_device{}());
  const int domain = opt.domain >= 0 ? opt.domain : dds::pick_free_domain(pick);
  if (opt.domain >= 0 && dds::domain_in_use(opt.domain)) {
    spdlog::warn("run: DDS domain {} is already in use on this host; if another railsan run is on it, the two will mix "
                 "(leave --domain out to get a free one)",
                 opt.domain);
  }
  std::vector<std::string> env;
  std::optional<Child> discovery;
  if (opt.transport == "shm" || opt.transport == "udp") {
    env.push_back("FASTRTPS_DEFAULT_PROFILES_FILE=" +
                  (fs::path(data_dir()) / "deploy" / "fastdds" / (opt.transport + ".xml")).string());
  } else if (opt.transport == "discovery") {
    const int port = 11811 + domain;
    env.push_back("FASTRTPS_DEFAULT_PROFILES_FILE=" + discovery_profile(logs, port).string());
    discovery.emplace("discovery server",
                      std::vector<std::string>{"/usr/bin/fast-discovery-server", "-i", "0", "-l", "127.0.0.1", "-p",
                                               std::to_string(port)},
                      std::vector<std::string>{}, logs / "discovery-server.log", -1);
  } else {
    throw std::invalid_argument(fmt::format("--transport {}: expected shm, udp or discovery", opt.transport));
  }

  int pipe_fds[2];
  if (pipe(pipe_fds) != 0) throw std::runtime_error("cannot create a pipe");
  std::vector<std::string> server_args{(bin / "railsan-server").string(),
                                       "--domain", std::to_string(domain),
                                       "--map", opt.map_path,
                                       "--agents", std::to_string(opt.robots),
                                       // its own robots only: a stray agent on the domain is refused
                                       "--max-agents", std::to_string(opt.robots),
                                       "--episodes", std::to_string(opt.episodes),
                                       "--first-episode", std::to_string(opt.first_episode),
                                       "--seed", std::to_string(opt.seed),
                                       "--out", out.string(),
                                       "--frame-every", std::to_string(opt.frame_every_steps),
                                       "--cell-px", std::to_string(opt.cell_px),
                                       "--mode", opt.mode,
                                       "--action-timeout-ms", std::to_string(opt.action_timeout_ms),
                                       "--tick-ms", std::to_string(opt.tick_ms),
                                       "--log-level", opt.log_level,
                                       "--progress"};
  if (opt.force) server_args.push_back("--force");
  if (!opt.security_dir.empty()) server_args.insert(server_args.end(), {"--security", opt.security_dir});
  if (opt.crowd == "wifi") server_args.insert(server_args.end(), {"--crowd", "wifi"});
  if (!opt.config_path.empty()) server_args.insert(server_args.end(), {"--config", opt.config_path});
  for (const auto& s : opt.overrides) server_args.insert(server_args.end(), {"--set", s});

  spdlog::info("run: railsan-server{} and {} railsan-agent process(es) on DDS domain {} ({} transport); logs in {}",
               opt.crowd == "wifi" ? ", railsan-wifi" : "", opt.robots, domain, opt.transport, logs.string());
  // railsan-wifi first: the server waits for its first update before the first episode. It stays on
  // the domain after its last update (a long --linger-s) until the run ends and it is told to stop.
  std::optional<Child> wifi;
  if (opt.crowd == "wifi") wifi.emplace("railsan-wifi", wifi_args(bin, opt, domain), env, logs / "wifi.log", -1);
  Child server("railsan-server", server_args, env, logs / "server.log", pipe_fds[1]);
  close(pipe_fds[1]);
  std::vector<Child> agents;
  agents.reserve(static_cast<std::size_t>(opt.robots));
  for (int k = 0; k < opt.robots; ++k) {
    std::vector<std::string> args{(bin / "railsan-agent").string(), "--id", std::to_string(k), "--policy", opt.policy,
                                  "--dqn-preset", opt.dqn_preset, "--domain", std::to_string(domain), "--log-level",
                                  opt.log_level};
    if (!opt.load_dir.empty()) args.insert(args.end(), {"--load", opt.load_dir});
    if (!opt.save_dir.empty()) {
      args.insert(args.end(), {"--save", opt.save_dir, "--checkpoint-every", std::to_string(opt.checkpoint_every)});
    }
    if (opt.save_replay) args.push_back("--save-replay");
    if (!opt.security_dir.empty()) args.insert(args.end(), {"--security", opt.security_dir});
    if (opt.eval) args.push_back("--eval");
    if (!opt.bodies.empty()) {
      const sim::RobotBody& b = opt.bodies.at(static_cast<std::size_t>(k));
      args.insert(args.end(), {"--footprint", std::to_string(b.footprint_radius_cells), "--speed", std::to_string(b.speed_cells)});
    }
    agents.emplace_back(fmt::format("railsan-agent {}", k), args, env, logs / fmt::format("agent-{}.log", k), -1);
  }

  // Read progress lines until the server ends; forward a stop request once.
  std::string pending;
  bool forwarded = false;
  bool all_agents_failed = false;
  bool wifi_failed = false;
  std::vector<bool> reported(agents.size(), false);
  pollfd pfd{pipe_fds[0], POLLIN, 0};
  // What the children hold in /dev/shm, looked at while they live: after a kill only that is removed,
  // never the segments of another run or of other DDS software on the host.
  dds::ShmOwnership shm_owned;
  const auto observe_shm = [&shm_owned](Child& c) {
    if (!c.poll()) shm_owned.observe(c.pid());  // not reaped yet: the pid is still this child's
  };
  // A look is ~0.4 ms per process (its maps), and this loop turns at every progress line: look every
  // 100 ms while the processes start and make their segments (5 s), then every 2 s (a writer may
  // create the port of a listener that has gone).
  const auto started = Clock::now();
  auto next_look = started;
  while (!server.poll()) {
    if (Clock::now() >= next_look) {
      observe_shm(server);
      for (auto& a : agents) observe_shm(a);
      if (wifi) observe_shm(*wifi);
      if (discovery) observe_shm(*discovery);
      next_look = Clock::now() + (Clock::now() - started < std::chrono::seconds(5) ? std::chrono::milliseconds(100)
                                                                                   : std::chrono::milliseconds(2000));
    }
    if (stop && !forwarded) {
      spdlog::warn("run: stopping: asking the server to finish the current step");
      server.signal(SIGINT);
      forwarded = true;
    }
    // railsan-wifi stays on the domain until the run ends: ending before means its recording (or
    // crowd) gave nothing to fold, and the server would wait for a first update in vain.
    if (wifi && !wifi_failed && wifi->poll()) {
      wifi_failed = true;
      spdlog::error("run: railsan-wifi ended (status {}) before the run: {}", wifi->status(), last_wifi_error(logs / "wifi.log"));
      if (!forwarded) {
        server.signal(SIGINT);
        forwarded = true;
      }
    }
    if (::poll(&pfd, 1, 100) > 0) {
      char buf[4096];
      const ssize_t n = read(pipe_fds[0], buf, sizeof buf);
      if (n > 0) {
        pending.append(buf, static_cast<std::size_t>(n));
        for (std::size_t nl; (nl = pending.find('\n')) != std::string::npos;) {
          LaunchProgress p;
          if (parse_progress_line(pending.substr(0, nl), p) && on_progress) on_progress(p);
          pending.erase(0, nl + 1);
        }
      }
    }
    std::size_t failed = 0;
    for (std::size_t k = 0; k < agents.size(); ++k) {
      // Agents leave with status 0 once the server announces the end of the run; anything else is news.
      if (!reported[k] && agents[k].poll()) {
        reported[k] = true;
        if (agents[k].status() != 0) {
          spdlog::warn("run: {} ended with status {}; see {}", agents[k].name(), agents[k].status(),
                       (logs / fmt::format("agent-{}.log", k)).string());
        }
      }
      failed += reported[k] && agents[k].status() != 0;
    }
    // Every agent failed: the server would only wait for its join timeout. Stop it now.
    if (!agents.empty() && failed == agents.size() && !forwarded) {
      spdlog::error("run: every railsan-agent failed; stopping the server (the end of {}:\n{})",
                    (logs / "agent-0.log").string(), tail_of(logs / "agent-0.log", 5));
      server.signal(SIGINT);
      forwarded = true;
      all_agents_failed = true;
    }
  }
  close(pipe_fds[0]);
  // The agents leave on the server's RUN_END; give them a moment, then insist.
  bool any_killed = server.signalled();
  for (auto& a : agents) {
    if (!a.wait_for(std::chrono::milliseconds(3000))) a.stop(std::chrono::milliseconds(3000));
    any_killed = any_killed || a.signalled();
  }
  if (wifi) {
    // SIGINT: its graceful stop (it has written its report if it got to the end of its input).
    wifi->signal(SIGINT);
    if (!wifi->wait_for(std::chrono::milliseconds(5000))) wifi->stop(std::chrono::milliseconds(3000));
    any_killed = any_killed || wifi->signalled();
    if (!wifi_failed && wifi->status() != 0 && wifi->status() != 130) {
      spdlog::warn("run: railsan-wifi ended with status {}; see {}:\n{}", wifi->status(), (logs / "wifi.log").string(),
                   tail_of(logs / "wifi.log", 5));
    }
    if (!wifi_failed && !fs::exists(out / "wifi.json")) {
      spdlog::error("run: railsan-wifi left no {} (its record accounting); see {}", (out / "wifi.json").string(),
                    (logs / "wifi.log").string());
      wifi_failed = true;
    }
  }
  if (discovery) {
    discovery->signal(SIGINT);  // its graceful shutdown
    if (!discovery->wait_for(std::chrono::milliseconds(3000))) discovery->stop(std::chrono::milliseconds(2000));
    any_killed = true;  // even a graceful discovery server leaves its shared-memory port files
  }
  if (any_killed) {
    // A process killed before it could remove its shared-memory segments leaves them in /dev/shm.
    for (const auto& p : dds::clean_shared_memory(shm_owned.families())) spdlog::debug("run: removed {}", p.string());
  }
  if (all_agents_failed) return 1;
  if (server.status() != 0 && server.status() != 130) {
    spdlog::error("run: railsan-server failed (status {}); the end of {}:\n{}", server.status(),
                  (logs / "server.log").string(), tail_of(logs / "server.log", 12));
  }
  if (wifi_failed && (server.status() == 0 || server.status() == 130)) return 1;
  return server.status();
}

}  // namespace railsan::cli
