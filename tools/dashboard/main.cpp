// railsan-dashboard: the live operations view of a run. It only subscribes to the run's DDS
// topics (it writes none) and serves what it sees over HTTP: the page, an event stream, the state
// as JSON, the frame as PNG and Prometheus metrics (docs/dashboard.md).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <thread>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "app/process.h"
#include "dashboard_options.h"
#include "dds/node.h"
#include "http_service.h"
#include "live_state.h"
#include "protocol/wire.h"
#include "sim/sim_config.h"

namespace railsan::dashboard {
namespace {

// The transport's Fast DDS profile (deploy/fastdds/), unless the environment names one.
void use_transport_profile(Transport t) {
  if (const char* set = std::getenv("FASTRTPS_DEFAULT_PROFILES_FILE"); set && *set) return;
  const char* env = std::getenv("RAILSAN_DATA_DIR");
  const std::filesystem::path profile = std::filesystem::path(env && *env ? env : RAILSAN_SOURCE_DATA_DIR) / "deploy" /
                                        "fastdds" / (std::string(to_string(t)) + ".xml");
  if (!std::filesystem::exists(profile)) {
    throw std::runtime_error(fmt::format("--transport {}: {} not found (set RAILSAN_DATA_DIR to the source tree)",
                                         to_string(t), profile.string()));
  }
  setenv("FASTRTPS_DEFAULT_PROFILES_FILE", profile.c_str(), 1);
}

// The run's topics, read into the state. Readers only: the dashboard can never command the fleet.
class Subscriptions {
 public:
  Subscriptions(const DashboardOptions& o, LiveState& state)
      : state_(state),
        node_(o.domain, "railsan-dashboard", [this](const std::string& owner) { state_.on_participant_lost(owner); },
              dds::Security{o.security_dir, "dashboard"}) {
    map_ = node_.reader<dds::topics::StationMap>([this](msg::StationMap&& m, const auto&) {
      try {
        state_.on_map(protocol::from_msg(m));
      } catch (const protocol::DecodeError& e) {
        if (++bad_maps_ <= 5) spdlog::warn("dashboard: a station map was refused: {}", e.what());
      }
    });
    frames_ = node_.reader<dds::topics::Heatmap>(
        [this](msg::HeatmapFrame&& f, const auto&) { state_.on_frame(protocol::from_msg(std::move(f))); });
    control_ = node_.reader<dds::topics::EpisodeControl>(
        [this](msg::EpisodeControl&& c, const auto&) { state_.on_control(protocol::from_msg(c)); });
    status_ = node_.reader<dds::topics::ServerStatus>(
        [this](msg::ServerStatus&& s, const auto&) { state_.on_status(protocol::from_msg(s)); });
    // Every agent's partition: results (per-robot rewards and wakes), hellos, telemetry.
    results_ = node_.reader<dds::topics::AgentResult>(
        [this](msg::AgentResult&& r, const auto&) { state_.on_result(protocol::from_msg(r)); }, dds::kAnyAgentPartition);
    hellos_ = node_.reader<dds::topics::AgentHello>(
        [this](msg::AgentHello&& h, const dds::fdds::SampleInfo& info) {
          state_.on_hello(protocol::from_msg(h), dds::participant_key(info));
        },
        dds::kAnyAgentPartition);
    telemetry_ = node_.reader<dds::topics::AgentTelemetry>(
        [this](msg::AgentTelemetry&& t, const auto&) { state_.on_telemetry(protocol::from_msg(t)); },
        dds::kAnyAgentPartition);
  }

 private:
  LiveState& state_;
  std::atomic<int> bad_maps_{0};
  dds::Node node_;  // before the readers: they are destroyed first
  std::unique_ptr<dds::Reader<dds::topics::StationMap>> map_;
  std::unique_ptr<dds::Reader<dds::topics::Heatmap>> frames_;
  std::unique_ptr<dds::Reader<dds::topics::EpisodeControl>> control_;
  std::unique_ptr<dds::Reader<dds::topics::ServerStatus>> status_;
  std::unique_ptr<dds::Reader<dds::topics::AgentResult>> results_;
  std::unique_ptr<dds::Reader<dds::topics::AgentHello>> hellos_;
  std::unique_ptr<dds::Reader<dds::topics::AgentTelemetry>> telemetry_;
};

int run(const DashboardOptions& o) {
  if (o.workers < o.max_streams + 2) {
    throw std::invalid_argument(fmt::format("--workers {} must exceed --max-streams {} by 2 at least (each live page "
                                            "holds a worker; the others answer everything else)",
                                            o.workers, o.max_streams));
  }
  use_transport_profile(o.transport);
  // The page and the PNG draw "clean" with the default config's threshold: the run's own is not on the wire.
  LiveState state(sim::SimConfig{}.cleaning.clean_threshold);
  HttpService http(o, state);
  const int port = http.bind();  // before DDS: a port in use fails at once
  Subscriptions subscriptions(o, state);
  std::printf("railsan-dashboard: http://%s:%d/ (domain %d)\n", o.bind.c_str(), port, o.domain);
  std::fflush(stdout);
  spdlog::info("dashboard: serving http://{}:{}/ for DDS domain {}", o.bind, port, o.domain);
  std::thread server([&] { http.serve(); });
  while (!app::stop_requested()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  http.stop();
  server.join();
  return 130;
}

}  // namespace
}  // namespace railsan::dashboard

int main(int argc, char** argv) {
  using namespace railsan;
  app::init_process("railsan-dashboard");
  CLI::App cli{"railsan-dashboard: the live view of a run (station, heatmap, robots, episodes, learning, rejections) "
               "over HTTP, from the run's DDS topics; it only reads them (docs/dashboard.md)"};
  dashboard::DashboardOptions o;
  o.add_to(cli);
  app::add_log_level_option(cli);
  try {
    cli.parse(argc, argv);
    return dashboard::run(o);
  } catch (const CLI::ParseError& e) {
    return cli.exit(e);
  } catch (const std::exception& e) {
    spdlog::error("railsan-dashboard: {}", e.what());
    return 1;
  }
}
