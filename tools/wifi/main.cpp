// railsan-wifi: passenger positions into the heatmap server. It reads WiFi sightings (a recording
// in CSV or Meraki-style JSON, or the simulated crowd), hashes every device id with a salt as it
// reads it, maps positions onto the station, groups them into clusters with the positioning
// error in mind, and publishes one update every --update-s seconds of station time over DDS
// (railsan/clusters and railsan/people). `generate` writes a synthetic recording instead.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "app/process.h"
#include "crowd_sim.h"
#include "dds/node.h"
#include "mapio/map_loader.h"
#include "protocol/wire.h"
#include "wifi/updates.h"
#include "wifi/wifi.h"
#include "wifi_options.h"

namespace railsan {
namespace {
namespace fs = std::filesystem;

// The salt of the keyed hash: a file's first line, else $RAILSAN_WIFI_SALT, else a fresh random
// one (ids are then not linkable across runs, which is the private default).
std::string load_salt(const std::string& salt_file) {
  if (!salt_file.empty()) {
    std::ifstream in(salt_file);
    std::string salt;
    if (!in || !std::getline(in, salt) || salt.empty()) {
      throw std::runtime_error(fmt::format("{}: cannot read a salt from its first line", salt_file));
    }
    return salt;
  }
  if (const char* env = std::getenv("RAILSAN_WIFI_SALT"); env && *env) return env;
  std::random_device rd;
  return fmt::format("{:08x}{:08x}{:08x}{:08x}", rd(), rd(), rd(), rd());
}

// Publishes a wifi::UpdateStream's updates over DDS, paced: update k goes out (time_k - first -
// skipped) / speed wall seconds after the first, so an empty stretch the stream skips is not waited
// for either. A stop request ends the wait (the update is then not published).
class Updater {
 public:
  Updater(const wifi::UpdateOptions& o, std::string source)
      : o_(o),
        source_(std::move(source)),
        node_(o.domain, "railsan-wifi", [](const std::string&) {}, dds::Security{o.security_dir, "wifi"}),
        clusters_(node_),
        people_(node_),
        stream_(o.update_s, o.window_s, o.link_m, [this](const wifi::Update& u) { return publish(u); }) {}

  void add(const wifi::Position& p) { stream_.add(p); }
  void finish() {
    if (!app::stop_requested()) stream_.finish();
  }
  // The last update is kept for readers that match late (TRANSIENT_LOCAL) only while we live.
  void linger() const {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                             std::chrono::duration<double>(o_.linger_s));
    while (std::chrono::steady_clock::now() < until && !app::stop_requested()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }
  const wifi::UpdateStream& stream() const { return stream_; }
  std::uint64_t updates() const { return stream_.updates(); }

 private:
  // Sleeps until `until` in short steps; false if a stop request came first.
  static bool sleep_until(std::chrono::steady_clock::time_point until) {
    while (!app::stop_requested()) {
      const auto now = std::chrono::steady_clock::now();
      if (now >= until) return true;
      std::this_thread::sleep_for(std::min<std::chrono::steady_clock::duration>(until - now, std::chrono::milliseconds(50)));
    }
    return false;
  }

  bool publish(const wifi::Update& u) {
    if (app::stop_requested()) return false;
    if (u.seq == 1) wall_start_ = std::chrono::steady_clock::now();
    if (o_.speed > 0.0) {
      const double station_s = u.time_s - stream_.first_s() - stream_.skipped_s();
      if (!sleep_until(wall_start_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                         std::chrono::duration<double>(station_s / o_.speed)))) {
        return false;
      }
    }
    protocol::ClusterObservation clusters{u.seq, u.time_s, source_, {}};
    for (const wifi::Cluster& k : u.clusters) clusters.clusters.push_back({k.x_m, k.y_m, k.radius_m, k.people});
    protocol::PeopleObservation people{u.seq, u.time_s, {}};
    for (const wifi::Position& p : u.people) people.people.push_back({p.anon_id, p.x_m, p.y_m, p.accuracy_m});
    msg::ClusterObservation c = protocol::to_msg(clusters);
    msg::PeopleObservation po = protocol::to_msg(people);
    people_.write(po);
    clusters_.write(c);
    spdlog::info("wifi: update {} at {:.0f} s: {} people in {} clusters", u.seq, u.time_s, u.people.size(), u.clusters.size());
    if (const auto skipped = stream_.periods_skipped(); skipped > reported_skipped_) {
      spdlog::info("wifi: {} empty update period(s) skipped so far (nobody in the window)", skipped);
      reported_skipped_ = skipped;
    }
    return true;
  }

  wifi::UpdateOptions o_;
  std::string source_;
  std::chrono::steady_clock::time_point wall_start_;
  std::uint64_t reported_skipped_ = 0;
  dds::Node node_;
  dds::Writer<dds::topics::Clusters> clusters_;
  dds::Writer<dds::topics::People> people_;
  wifi::UpdateStream stream_;
};

// What was read but never published (the process stopped before an update carried it) is not
// used: read = used + rejected stays exact.
void count_unpublished(wifi::Accounting& a, const wifi::UpdateStream& stream) {
  const std::uint64_t n = std::min(stream.unpublished(), a.used);
  if (n == 0) return;
  a.used -= n;
  a.rejected[wifi::name_of(wifi::Reject::not_published)] += n;
}

// The report path is checked before anything runs: a missing folder is news at the start, not
// after a whole replay.
void check_report_path(const std::string& path) {
  if (path.empty()) return;
  const fs::path parent = fs::absolute(fs::path(path)).parent_path();
  std::error_code ec;
  if (!fs::is_directory(parent, ec)) {
    throw std::runtime_error(fmt::format("--report {}: the folder {} does not exist", path, parent.string()));
  }
  if (fs::is_directory(path, ec)) throw std::runtime_error(fmt::format("--report {}: is a folder, not a file", path));
}

// Written whole or not at all (a watcher may be waiting for it). Keys beyond the original five
// appear only when they say something, so that a plain replay's report is what it always was.
void write_report(const std::string& path, const wifi::Accounting& a, const wifi::UpdateStream* stream, std::uint64_t updates) {
  if (path.empty()) return;
  nlohmann::json j{{"read", a.read}, {"used", a.used}, {"rejected_total", a.rejected_total()},
                   {"rejected", a.rejected}, {"updates", updates}};
  if (stream && stream->periods_skipped() > 0) j["periods_skipped"] = stream->periods_skipped();
  if (a.stopped) j["stopped"] = true;
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    out << j.dump(2) << "\n";
    if (!out.flush()) throw std::runtime_error(fmt::format("--report {}: cannot write {}", path, tmp));
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw std::runtime_error(fmt::format("--report {}: cannot write it ({})", path, ec.message()));
}

// A recording is a file (or a pipe): a folder or a device such as /dev/zero is not one.
void check_recording(const std::string& path) {
  std::error_code ec;
  const auto status = fs::status(path, ec);
  if (ec || !fs::exists(status)) throw std::runtime_error(fmt::format("{}: no such recording", path));
  if (fs::is_directory(status)) throw std::runtime_error(fmt::format("{}: not a recording: it is a folder", path));
  if (!fs::is_regular_file(status) && !fs::is_fifo(status)) {
    throw std::runtime_error(fmt::format("{}: not a recording: not a regular file or a pipe", path));
  }
}

// Rejections in the log: each reason's first few with their line and field, then how many more.
class RejectLog {
 public:
  explicit RejectLog(std::string source) : source_(std::move(source)) {}
  void operator()(const wifi::RecordError& e) {
    if (!first_) first_ = e;
    const std::uint64_t n = ++count_[e.reason];
    if (n <= kPerReason) spdlog::warn("wifi: {}", wifi::describe(e, source_));
    else if (n == kPerReason + 1) spdlog::warn("wifi: {}: more records rejected as {}; the report counts them", source_, wifi::name_of(e.reason));
  }
  const std::optional<wifi::RecordError>& first() const { return first_; }

 private:
  static constexpr std::uint64_t kPerReason = 5;
  std::string source_;
  std::map<wifi::Reject, std::uint64_t> count_;
  std::optional<wifi::RecordError> first_;
};

wifi::CrowdProfile profile_from(double scale) {
  wifi::CrowdProfile p;
  p.scale = scale;
  return p;
}

// The crowd's trains: --timetable FILE, `none` for the fixed headway, or by default the station
// file's own `timetable:` (the fixed headway when it names none).
void set_trains(wifi::CrowdSimulator& crowd, const std::vector<wifi::Place>& places, const std::string& station,
                const std::string& option, const wifi::CrowdProfile& profile) {
  const std::string path = option.empty() ? wifi::timetable_path_of(station) : option == "none" ? "" : option;
  if (path.empty()) {
    spdlog::info("wifi: no timetable ({}): a train every {:.0f} s at a random gate",
                 option.empty() ? station + " names none" : "--timetable none", profile.train_every_s);
    return;
  }
  const auto gates = static_cast<int>(std::ranges::count_if(places, [](const wifi::Place& p) { return p.kind == "gate"; }));
  std::vector<wifi::TrainEvent> trains = wifi::load_timetable(path, gates);
  const auto arrivals = std::ranges::count_if(trains, [](const wifi::TrainEvent& t) { return t.arrival; });
  spdlog::info("wifi: timetable {}: {} arrivals, {} departures", path, arrivals,
               static_cast<std::ptrdiff_t>(trains.size()) - arrivals);
  crowd.set_timetable(std::move(trains));
}

// replay: the recording's sightings, published as updates; its accounting in --report.
int replay(const wifi::WifiOptions& o, const sim::StationMap& map, const wifi::StationFrame& frame) {
  check_recording(o.recording);
  check_report_path(o.report);
  std::ifstream in(o.recording, std::ios::binary);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot open the recording", o.recording));
  Updater updater(o.updates, "replay " + fs::path(o.recording).filename().string());
  RejectLog rejections(o.recording);
  wifi::ReadOptions read_options;
  read_options.stop = [] { return app::stop_requested().load(); };
  read_options.on_reject = [&](const wifi::RecordError& e) { rejections(e); };
  wifi::Accounting a = wifi::read_recording(in, frame, map, load_salt(o.salt_file),
                                            [&](const wifi::Position& p) { updater.add(p); }, read_options);
  updater.finish();
  a.stopped = a.stopped || app::stop_requested();
  count_unpublished(a, updater.stream());
  write_report(o.report, a, &updater.stream(), updater.updates());
  spdlog::info("wifi: {}: {}; {} update(s) published", o.recording, wifi::describe(a), updater.updates());
  std::printf("%s\n", wifi::describe(a).c_str());
  std::fflush(stdout);
  if (a.used == 0 && !a.stopped) {
    // Nothing to publish: say so now (the launcher shows this line and stops the run).
    std::string first;
    if (rejections.first()) first = "; the first: " + wifi::describe(*rejections.first(), o.recording);
    spdlog::error("wifi: {}: no usable record ({}){}", o.recording, wifi::describe(a), first);
    return 1;
  }
  updater.linger();
  return app::stop_requested() ? 130 : 0;
}

// The simulated crowd at --from-h, after half an hour of warm-up, unseen, so that the station is
// not empty at the first sighting.
wifi::CrowdSimulator start_crowd(const wifi::WifiOptions& o, const std::shared_ptr<const sim::StationMap>& map) {
  const wifi::CrowdOptions& w = o.crowd;
  const std::vector<wifi::Place> places = wifi::load_places(o.station, *map);
  const wifi::CrowdProfile profile = profile_from(w.scale);
  wifi::CrowdSimulator crowd(map, places, profile, w.seed);
  set_trains(crowd, places, o.station, w.timetable, profile);
  crowd.start_at(std::max(0.0, w.from_h * 3600.0 - 1800.0));
  crowd.run_until(w.from_h * 3600.0, [](const wifi::Sighting&) {});
  return crowd;
}

// generate: the crowd's sightings to a CSV recording, written whole or not at all.
int generate(const wifi::WifiOptions& o, wifi::CrowdSimulator& crowd) {
  const fs::path tmp = o.out + ".tmp";
  std::ofstream file(tmp);
  if (!file) throw std::runtime_error(fmt::format("{}: cannot write", o.out));
  wifi::write_csv_header(file);
  std::uint64_t lines = 0;
  crowd.run_until(o.crowd.to_h * 3600.0, [&](const wifi::Sighting& s) {
    wifi::write_csv_record(file, s.time_s, s.device, s.x_m, s.y_m, s.accuracy_m);
    ++lines;
  });
  file.close();
  fs::rename(tmp, o.out);
  spdlog::info("wifi: wrote {} sightings ({:.1f} to {:.1f} h, scale {}) to {}", lines, o.crowd.from_h, o.crowd.to_h,
               o.crowd.scale, o.out);
  return 0;
}

// simulate: the crowd's sightings go through the same anonymisation, mapping and checks as a
// recording's, and are published as updates.
int simulate(const wifi::WifiOptions& o, const sim::StationMap& map, wifi::CrowdSimulator& crowd) {
  check_report_path(o.report);
  const std::string salt = load_salt(o.salt_file);
  Updater updater(o.updates, "simulated");
  wifi::Accounting a;
  const auto on_sighting = [&](const wifi::Sighting& s) {
    ++a.read;
    const auto cell = wifi::to_cell(wifi::StationFrame{}, map, s.x_m, s.y_m);  // the crowd lives in the map frame
    if (!cell) return a.reject(wifi::Reject::outside_station);
    if (!map.is_free(*cell)) return a.reject(wifi::Reject::in_obstacle);
    ++a.used;
    updater.add({s.time_s, wifi::anonymize(s.device, salt), s.x_m, s.y_m, s.accuracy_m, *cell});
  };
  // A minute of station time at a time, so that a stop request ends the crowd there (what it had
  // published is what the report counts).
  const double end_s = o.crowd.to_h * 3600.0;
  for (double t = o.crowd.from_h * 3600.0; t < end_s && !app::stop_requested();) {
    t = std::min(t + 60.0, end_s);
    crowd.run_until(t, on_sighting);
  }
  updater.finish();
  a.stopped = app::stop_requested();
  count_unpublished(a, updater.stream());
  write_report(o.report, a, &updater.stream(), updater.updates());
  std::printf("%s\n", wifi::describe(a).c_str());
  std::fflush(stdout);
  updater.linger();
  return app::stop_requested() ? 130 : 0;
}

}  // namespace

int wifi_main(int argc, char** argv) {
  app::init_process("railsan-wifi");
  CLI::App cli{"railsan-wifi: anonymous passenger positions (a WiFi recording or a simulated crowd) into the heatmap "
               "server over DDS"};
  cli.require_subcommand(1);
  cli.fallthrough();  // --log-level may follow the subcommand
  app::add_log_level_option(cli);
  wifi::WifiOptions o;
  o.add_to(cli);
  try {
    cli.parse(argc, argv);
    if (o.crowd.to_h <= o.crowd.from_h && o.command != wifi::WifiCommand::replay) {
      throw std::invalid_argument("--to-h must be after --from-h");
    }
    if (o.station.empty()) o.station = (fs::path(o.map_path).parent_path() / "wifi.yaml").string();
    const auto map = std::make_shared<const sim::StationMap>(mapio::load_station_map(o.map_path));
    const wifi::StationFrame frame = wifi::load_station_frame(o.station);
    if (o.command == wifi::WifiCommand::replay) return replay(o, *map, frame);
    wifi::CrowdSimulator crowd = start_crowd(o, map);
    return o.command == wifi::WifiCommand::generate ? generate(o, crowd) : simulate(o, *map, crowd);
  } catch (const CLI::ParseError& e) {
    return cli.exit(e);
  } catch (const std::exception& e) {
    spdlog::error("wifi: {}", e.what());
    return 1;
  }
}

}  // namespace railsan

int main(int argc, char** argv) { return railsan::wifi_main(argc, argv); }
