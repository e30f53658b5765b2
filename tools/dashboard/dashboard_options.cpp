#include "dashboard_options.h"

#include <stdexcept>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "app/declare.h"

namespace railsan::dashboard {

std::string_view to_string(Transport t) { return t == Transport::shm ? "shm" : "udp"; }

Transport parse_transport(std::string_view text) {
  if (text == "shm") return Transport::shm;
  if (text == "udp") return Transport::udp;
  throw std::invalid_argument(fmt::format("--transport {}: expected shm or udp", text));
}

// railsan-dashboard's options, in the order its --help shows them.
template <typename V>
void declare(V& v, DashboardOptions& o) {
  v.option("--domain", o.domain, "DDS domain id of the run to watch").check(CLI::Range(0, 232)).capture_default_str();
  v.choice("--transport", o.transport, "shm (the run is on this host) or udp", {"shm", "udp"}, parse_transport);
  v.option("--bind", o.bind, "address to serve HTTP on (0.0.0.0: every interface)").capture_default_str();
  v.option("--port", o.port, "TCP port to serve HTTP on (0: a free one, printed)").check(CLI::Range(0, 65535))
      .capture_default_str();
  v.option("--max-streams", o.max_streams, "live pages (/events streams) at once; more are refused with 503")
      .check(CLI::Range(1, 64)).capture_default_str();
  v.option("--workers", o.workers, "HTTP worker threads (each stream holds one)").check(CLI::Range(2, 128))
      .capture_default_str();
  v.option("--max-rate", o.max_rate_hz, "events per second per live page at most").check(CLI::Range(0.1, 1000.0))
      .capture_default_str();
  v.option("--cell-px", o.cell_px, "pixels per cell of /frame.png").check(CLI::Range(1, 16)).capture_default_str();
  v.option("--security", o.security_dir,
           "join with DDS-Security from this folder (deploy/security/make-pki.sh), as identity 'dashboard' (read only)");
}

constexpr auto kDeclare = [](auto& v, DashboardOptions& o) { declare(v, o); };

void DashboardOptions::add_to(CLI::App& app) { app::add_declared(app, *this, kDeclare); }
std::vector<std::string> DashboardOptions::to_argv() const { return app::argv_of(*this, kDeclare); }

}  // namespace railsan::dashboard
