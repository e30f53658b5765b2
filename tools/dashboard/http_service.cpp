#include "http_service.h"

#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <httplib.h>
#include <spdlog/spdlog.h>

#include "page.h"

namespace railsan::dashboard {
namespace {

using Clock = std::chrono::steady_clock;

// Accepted connections waiting for a worker, at most; then the accept loop waits.
constexpr std::size_t kMaxPendingConnections = 16;
constexpr int kTimeoutS = 2;                  // a read or write that makes no progress for this long ends the connection
constexpr std::size_t kKeepAliveRequests = 20;  // requests per connection
constexpr auto kStreamHeartbeat = std::chrono::seconds(5);   // an SSE comment when nothing changed, so dead peers are found

// cpp-httplib's ThreadPool queues every accepted connection without limit; this one holds at most
// kMaxPendingConnections and makes the accept loop wait for a free place.
class BoundedPool final : public httplib::TaskQueue {
 public:
  explicit BoundedPool(int workers) {
    for (int i = 0; i < workers; ++i) threads_.emplace_back([this] { work(); });
  }
  void enqueue(std::function<void()> fn) override {
    std::unique_lock<std::mutex> lock(mutex_);
    room_.wait(lock, [&] { return jobs_.size() < kMaxPendingConnections || shutdown_; });
    jobs_.push_back(std::move(fn));
    ready_.notify_one();
  }
  void shutdown() override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      shutdown_ = true;
    }
    ready_.notify_all();
    room_.notify_all();
    for (auto& t : threads_) t.join();
  }

 private:
  void work() {
    for (;;) {
      std::function<void()> fn;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        ready_.wait(lock, [&] { return !jobs_.empty() || shutdown_; });
        if (jobs_.empty()) return;  // shut down, and nothing left to close
        fn = std::move(jobs_.front());
        jobs_.pop_front();
        room_.notify_one();
      }
      fn();
    }
  }
  std::mutex mutex_;
  std::condition_variable ready_, room_;
  std::deque<std::function<void()>> jobs_;
  std::vector<std::thread> threads_;
  bool shutdown_ = false;
};

const std::set<std::string> kPaths{"/", "/events", "/api/state", "/frame.png", "/metrics"};

void plain(httplib::Response& res, int status, const std::string& text) {
  res.status = status;
  res.set_content(text + "\n", "text/plain; charset=utf-8");
}

}  // namespace

HttpService::HttpService(const DashboardOptions& options, LiveState& state)
    : opt_(options), state_(state), server_(std::make_unique<httplib::Server>()) {
  const int workers = opt_.workers;
  server_->new_task_queue = [workers] { return new BoundedPool(workers); };
  server_->set_read_timeout(kTimeoutS, 0);
  server_->set_write_timeout(kTimeoutS, 0);
  server_->set_keep_alive_timeout(kTimeoutS);
  server_->set_keep_alive_max_count(kKeepAliveRequests);
  server_->set_payload_max_length(1024);  // every endpoint is a GET: no body worth reading
  routes();
}

HttpService::~HttpService() { stop(); }

int HttpService::bind() {
  const int port = opt_.port == 0 ? server_->bind_to_any_port(opt_.bind) : (server_->bind_to_port(opt_.bind, opt_.port) ? opt_.port : -1);
  if (port <= 0) {
    throw std::runtime_error(fmt::format("--bind {} --port {}: cannot listen there (address not on this host, or "
                                         "the port in use)", opt_.bind, opt_.port));
  }
  return port;
}

void HttpService::serve() { server_->listen_after_bind(); }

void HttpService::stop() {
  stopping_ = true;
  state_.close();
  server_->stop();
}

void HttpService::routes() {
  // 404 for an unknown path, 405 (with Allow) for a known one asked with another method than GET.
  server_->set_pre_routing_handler([](const httplib::Request& req, httplib::Response& res) {
    if (!kPaths.count(req.path)) {
      plain(res, 404, fmt::format("{}: no such page; try / /events /api/state /frame.png /metrics",
                                  req.path.substr(0, 200)));
      return httplib::Server::HandlerResponse::Handled;
    }
    if (req.method != "GET" && req.method != "HEAD") {
      res.set_header("Allow", "GET, HEAD");
      plain(res, 405, fmt::format("{} {}: only GET is served here", req.method.substr(0, 20), req.path));
      return httplib::Server::HandlerResponse::Handled;
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });
  server_->set_error_handler([](const httplib::Request&, httplib::Response& res) {
    if (res.body.empty()) plain(res, res.status, fmt::format("HTTP {}: the request was refused", res.status));
  });

  server_->Get("/", [](const httplib::Request&, httplib::Response& res) {
    res.set_header("Cache-Control", "no-store");
    res.set_content(page_html(), "text/html; charset=utf-8");
  });
  server_->Get("/api/state", [this](const httplib::Request& req, httplib::Response& res) {
    res.set_header("Cache-Control", "no-store");
    res.set_content(state_.state_json(req.has_param("grid"), true).dump(), "application/json");
  });
  server_->Get("/metrics", [this](const httplib::Request&, httplib::Response& res) {
    res.set_content(state_.metrics_text(), "text/plain; version=0.0.4; charset=utf-8");
  });
  server_->Get("/frame.png", [this](const httplib::Request&, httplib::Response& res) {
    const std::vector<std::uint8_t> png = state_.frame_png(opt_.cell_px);
    if (png.empty()) return plain(res, 503, "no station map received yet: is a railsan-server running on this domain?");
    res.set_header("Cache-Control", "no-store");
    res.set_content(std::string(png.begin(), png.end()), "image/png");
  });
  server_->Get("/events", [this](const httplib::Request&, httplib::Response& res) {
    if (streams_.fetch_add(1) >= opt_.max_streams) {
      --streams_;
      return plain(res, 503, fmt::format("{} live pages are open already (railsan-dashboard --max-streams {}); close "
                                         "one and reload", opt_.max_streams, opt_.max_streams));
    }
    res.set_header("Cache-Control", "no-store");
    const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / opt_.max_rate_hz));
    // Each event is the whole newest state, so a slow reader skips states instead of queueing
    // them; the first one lets a page that connects mid-run catch up. The histories (episodes,
    // telemetry) go along only when they grew since this stream last sent them.
    struct Stream {
      std::uint64_t seen = ~std::uint64_t{0}, history_sent = ~std::uint64_t{0};
      Clock::time_point next{};
    };
    auto stream = std::make_shared<Stream>();
    res.set_chunked_content_provider(
        "text/event-stream",
        [this, stream, period](std::size_t, httplib::DataSink& sink) {
          if (stopping_) return false;
          std::this_thread::sleep_until(stream->next);
          const std::uint64_t v = state_.wait_for_change(stream->seen, Clock::now() + kStreamHeartbeat);
          if (stopping_) return false;
          std::string event;
          if (v == stream->seen) {
            event = ": nothing new\n\n";
          } else {
            const std::uint64_t history = state_.history_version();
            nlohmann::json s = state_.state_json(true, history != stream->history_sent);
            stream->history_sent = history;
            stream->seen = v;
            event = "event: state\ndata: " + s.dump() + "\n\n";
          }
          stream->next = Clock::now() + period;
          return sink.write(event.data(), event.size());
        },
        [this](bool) { --streams_; });
  });
}

}  // namespace railsan::dashboard
