#pragma once
// railsan-dashboard's HTTP side (cpp-httplib): the page, the event stream, the state as JSON, the
// frame as PNG and the Prometheus metrics, with every resource a client can take bounded: a fixed
// pool of workers and a short queue of accepted connections (the accept loop waits when it is full,
// and further connections wait in the kernel's backlog), read and write timeouts, a cap on
// keep-alive requests, no request bodies, and a cap on live streams (more get 503).
#include <atomic>
#include <memory>
#include <string>

#include "dashboard_options.h"
#include "live_state.h"

namespace httplib {
class Server;
}

namespace railsan::dashboard {

class HttpService {
 public:
  HttpService(const DashboardOptions& options, LiveState& state);
  ~HttpService();
  HttpService(const HttpService&) = delete;
  HttpService& operator=(const HttpService&) = delete;

  // Binds --bind:--port (a free port for 0); throws std::runtime_error naming both when it cannot.
  // Returns the port.
  int bind();
  // Serves until stop(); call from one thread.
  void serve();
  void stop();
  int streams() const { return streams_.load(); }

 private:
  void routes();
  const DashboardOptions& opt_;
  LiveState& state_;
  std::unique_ptr<httplib::Server> server_;
  std::atomic<int> streams_{0};
  std::atomic<bool> stopping_{false};
};

}  // namespace railsan::dashboard
