// What each process of a `railsan run` is started with: the run's options, completed with what
// only the launcher knows (the domain it picked, the fleet size, the robot's number and body); and
// the options of how the processes meet (DdsOptions).
#include <filesystem>
#include <stdexcept>

#include <fmt/format.h>

#include "app/declare.h"
#include "launcher.h"

namespace railsan::cli {

std::string_view to_string(Transport t) {
  switch (t) {
    case Transport::shm: return "shm";
    case Transport::udp: return "udp";
    case Transport::discovery: return "discovery";
  }
  return "?";
}

Transport parse_transport(std::string_view text) {
  if (text == "shm") return Transport::shm;
  if (text == "udp") return Transport::udp;
  if (text == "discovery") return Transport::discovery;
  throw std::invalid_argument(fmt::format("--transport {}: expected shm, udp or discovery", text));
}

template <typename V>
void declare(V& v, DdsOptions& o) {
  v.choice("--transport", o.transport, "shm (one host), udp, or discovery (a Fast DDS Discovery Server)",
           {"shm", "udp", "discovery"}, parse_transport);
  v.option("--domain", o.domain, "DDS domain id (default: one at random, so runs do not mix)").check(CLI::Range(0, 232));
  v.option("--security", o.security_dir,
           "run every process with DDS-Security from this folder (deploy/security/make-pki.sh; docs/security.md)");
}

// The declaration as a value, for app::add_declared and app::argv_of.
constexpr auto kDeclare = [](auto& v, DdsOptions& o) { declare(v, o); };

void DdsOptions::add_to(CLI::App& app) { app::add_declared(app, *this, kDeclare); }
std::vector<std::string> DdsOptions::to_argv() const { return app::argv_of(*this, kDeclare); }

server::ServerOptions server_options_for(const LaunchOptions& opt, int domain) {
  server::ServerOptions s = opt.server;
  s.domain = domain;
  s.min_agents = opt.robots;
  s.max_agents = opt.robots;  // its own robots only: a stray agent on the domain is refused
  s.progress = true;
  s.security_dir = opt.dds.security_dir;
  return s;
}

agent::AgentOptions agent_options_for(const LaunchOptions& opt, int robot, int domain) {
  agent::AgentOptions a = opt.agent;
  a.id = static_cast<std::uint32_t>(robot);
  a.domain = domain;
  a.security_dir = opt.dds.security_dir;
  a.ros2 = opt.server.ros2;  // `railsan run --ros2`: the robots publish their goals too
  a.ros_domain = opt.server.ros_domain;
  if (!opt.bodies.empty()) {
    const sim::RobotBody& b = opt.bodies.at(static_cast<std::size_t>(robot));
    a.footprint_radius_cells = b.footprint_radius_cells;
    a.speed_cells = b.speed_cells;
  }
  return a;
}

wifi::WifiOptions run_wifi_defaults() {
  wifi::WifiOptions w;
  w.crowd.from_h = 8.0;
  w.crowd.to_h = 24.0;
  w.updates.speed = 15.0;
  return w;
}

void add_dashboard_option(CLI::App& cmd, LaunchOptions& launch) {
  cmd.add_option("--dashboard", launch.dashboard_port,
                 "start railsan-dashboard beside the run, on this port (8080 when none is given; 0: a free one), and "
                 "print its URL (docs/dashboard.md)")
      ->expected(0, 1)->default_str("8080")->check(CLI::Range(0, 65535));
}

// The dashboard watches the run's domain over its transport (the launcher's profile, through the
// environment), as identity "dashboard" of the run's PKI.
dashboard::DashboardOptions dashboard_options_for(const LaunchOptions& opt, int domain) {
  dashboard::DashboardOptions d;
  d.domain = domain;
  d.port = opt.dashboard_port;
  d.security_dir = opt.dds.security_dir;
  return d;
}

wifi::WifiOptions wifi_options_for(const LaunchOptions& opt, int domain) {
  wifi::WifiOptions w = opt.wifi;
  w.command = w.recording.empty() ? wifi::WifiCommand::simulate : wifi::WifiCommand::replay;
  w.map_path = opt.server.map_path;
  w.crowd.seed = opt.server.seed;
  w.updates.domain = domain;
  // It stays on the domain after its last update until the run ends and it is told to stop.
  w.updates.linger_s = 86400;
  w.updates.security_dir = opt.dds.security_dir;
  w.report = (std::filesystem::path(opt.server.out) / "wifi.json").string();
  return w;
}

}  // namespace railsan::cli
