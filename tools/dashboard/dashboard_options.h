#pragma once
// railsan-dashboard's options, declared once: `add_to` puts them on its command line, `to_argv`
// turns a set of them back into one (for a launcher that starts it beside a run).
#include <string>
#include <string_view>
#include <vector>

namespace CLI {
class App;
}

namespace railsan::dashboard {

// How the dashboard meets the run: Fast DDS's shared memory (one host) or UDP. The profile of
// deploy/fastdds/ is used unless FASTRTPS_DEFAULT_PROFILES_FILE names one already.
enum class Transport { shm, udp };
std::string_view to_string(Transport t);
Transport parse_transport(std::string_view text);  // throws std::invalid_argument naming the choices

struct DashboardOptions {
  int domain = 0;
  Transport transport = Transport::shm;
  std::string bind = "127.0.0.1";
  int port = 8080;           // 0: a free port, printed with the URL
  int max_streams = 8;       // /events clients at once; more get 503
  int workers = 12;          // HTTP threads: every stream holds one, the others answer the rest
  double max_rate_hz = 10;   // events per second per stream at most (the newest state, never a queue)
  int cell_px = 4;           // pixels per cell of /frame.png
  std::string security_dir;  // DDS-Security: deploy/security/make-pki.sh's folder (identity "dashboard")

  void add_to(CLI::App& app);
  std::vector<std::string> to_argv() const;
  bool operator==(const DashboardOptions&) const = default;
};

}  // namespace railsan::dashboard
