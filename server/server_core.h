#pragma once
// The heatmap server without DDS: admission of agents, the lockstep and real-time step loops,
// resume from a persisted state, the WiFi crowd folded into the heatmap, the counters and the
// summary. Events come in through the on_* methods (any thread: they take the core's own locks);
// what goes out goes through a ServerPort, which the DDS adapter (server_app.cpp) implements and the
// unit tests fake. The run folder, server-state.bin, telemetry.csv and the heartbeat are written
// here, through runlog, checkpoint and app.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/process.h"
#include "checkpoint/server_state.h"
#include "lockstep.h"
#include "protocol/messages.h"
#include "protocol/server_status.h"
#include "runlog/run_folder.h"
#include "runner/run_options.h"
#include "runner/summary.h"
#include "runner/recorder.h"
#include "server_app.h"
#include "sim/episode.h"

namespace railsan::server {

using Clock = std::chrono::steady_clock;

// What the core needs of its transport.
class ServerPort {
 public:
  virtual ~ServerPort() = default;
  // Waits until `until` at most for one incoming event and hands it to the core's on_* methods.
  virtual void handle_next_event(Clock::time_point until) = 0;
  virtual void publish_map(const sim::StationMap& map, std::uint32_t run_id) = 0;
  virtual void publish_frame(protocol::HeatmapFrame frame) = 0;
  virtual void publish_result(const protocol::AgentResult& result) = 0;
  virtual void publish_control(const protocol::EpisodeControl& control) = 0;
  // An agent joined: its results' way out is made before its first episode.
  virtual void agent_joined(std::uint32_t agent_id) = 0;
  // The end of the run: the agents must hear RUN_END, and a matched observer the last frames,
  // before the port goes away (bounded by timeout_ms per writer).
  virtual void flush_writes(int timeout_ms) = 0;
  // The counters for observers (railsan/server_status); a port without observers ignores them.
  virtual void publish_status(const protocol::ServerStatus&) {}
  // The transport's own counts for summary.json ("dds").
  virtual nlohmann::json transport_counts() const = 0;
};

class ServerCore {
 public:
  // Loads the map and the config and opens the run folder (or the state to resume from): throws
  // with a message naming the file on anything that does not fit.
  ServerCore(const ServerOptions& options, const std::atomic<bool>& stop, std::uint32_t run_id);
  ServerCore(const ServerCore&) = delete;
  ServerCore& operator=(const ServerCore&) = delete;

  // Plays the run through `port`; returns the process exit status.
  int run(ServerPort& port);

  std::uint32_t run_id() const { return run_id_; }
  const sim::StationMap& map() const { return *map_; }

  // ---- events in (any thread) ----
  // A hello, and the partitions its writer was announced in.
  void on_hello(const Hello& hello, const std::vector<std::string>& partitions);
  // An action: taken or rejected; true when it completed the open step.
  bool on_action(const ActionSample& action);
  void on_telemetry(const protocol::AgentTelemetry& telemetry, const std::string& owner);
  // A participant left: its agents are lost. Returns every agent id the server has known (the
  // fleet, whose reader sets stay open).
  std::set<std::uint32_t> on_participant_lost(const std::string& owner);
  // Discovery saw a writer of `owner`: a participant dropped when its lease expired (a machine too
  // loaded to announce in time) is back, and so are its agents, from the next episode. The agent
  // itself may never have noticed (it kept hearing the server), so it would not say hello again.
  void on_participant_seen(const std::string& owner);
  void on_clusters(const protocol::ClusterObservation& observation);
  // A sample that an agent's guarded reader refused; `telemetry`: it was a telemetry sample.
  void on_guard_drop(const char* topic, bool telemetry, protocol::GuardDrop drop, std::uint32_t named_id);
  // Anything else refused before it reached the core (e.g. a reader the transport would not open).
  void reject(Rejection r, const std::string& what);

  // What the counters say (tests and summary.json).
  std::uint64_t rejections(Rejection r) const;
  std::uint64_t steps_played() const { return steps_played_; }
  std::uint64_t steps_with_missing_actions() const { return steps_with_missing_actions_; }
  std::uint64_t agents_lost() const;
  std::vector<std::uint32_t> live_agents() const;

 private:
  struct WifiState {
    std::uint64_t samples = 0, observations = 0, last_seq = 0, updates_folded = 0, clusters_folded = 0;
    std::map<std::string, std::uint64_t> rejected;
    std::vector<sim::ObservedGroup> latest;
  };
  struct EpisodePlay;

  // server_core.cpp: the persisted state (--resume).
  std::filesystem::path state_file() const;
  checkpoint::Fingerprint fingerprint() const;
  std::optional<checkpoint::ServerState> load_resumable_state();
  std::unique_ptr<runlog::RunFolder> open_folder();
  sim::Episode restore_episode(const sim::EpisodeSnapshot& snapshot);
  std::vector<runlog::EpisodeRow> finished_rows() const;
  void restore_counters();
  void save_state(checkpoint::ServerState& st);
  void persist(int e, const std::vector<std::uint32_t>& team, const sim::Episode& episode);
  void persist_between(int next_episode, bool finished);

  // episode_loop.cpp: the run and its episodes.
  int play_run(runner::RunResult& result, int first);
  std::optional<runlog::EpisodeRow> play_episode(int e, const checkpoint::ServerState* from);
  sim::Episode start_episode(int e, const checkpoint::ServerState* from, const std::vector<std::uint32_t>& team);
  void open_step(const EpisodePlay& play);
  bool play_step(EpisodePlay& play);
  void count_step(const EpisodePlay& play, bool all_in, Clock::time_point opened,
                  const std::vector<std::uint32_t>& missing);
  void fold_observed(sim::Episode& ep);
  bool pump_until(Clock::time_point deadline, const std::function<bool()>& done);
  bool wait_for_agents(std::size_t needed);
  void wait_for_team(const std::vector<std::uint32_t>& team);
  void wait_for_wifi();
  std::string policy_label(const std::vector<std::uint32_t>& team) const;
  void publish_control(protocol::EpisodeEvent kind, int episode, const sim::Episode* ep,
                       const std::vector<std::uint32_t>& team);
  void publish_frame(int episode, const sim::Episode& ep, double team_reward);
  void publish_results(int episode, const sim::StepOutcome& out, const std::vector<std::uint32_t>& team);
  // The status, at most every kStatusPeriod unless `now` (an episode's or the run's end).
  void publish_status(std::uint32_t episode, std::uint32_t step, bool now);

  // summary.cpp: the end of the run.
  void collect_last_telemetry();
  bool fleet_did_not_play() const;
  void finish(const runner::RunResult& result);
  nlohmann::json counters_json();

  // admission.cpp
  void write_telemetry_row(const protocol::AgentTelemetry& t);

  ServerOptions opt_;
  const std::atomic<bool>& stop_;
  ServerPort* port_ = nullptr;  // while run() runs
  sim::SimConfig config_;
  std::shared_ptr<const sim::StationMap> map_;
  std::uint32_t run_id_;
  std::uint64_t map_hash_;
  protocol::HelloTerms hello_terms_;  // what a hello must agree with: this run, its map, the default body
  mutable std::mutex state_mutex_;  // registry, coordinator, rejections, agents_lost_: main thread and action listener
  AgentRegistry registry_;
  LockstepCoordinator coordinator_;
  RejectionCounts rejections_;
  std::optional<checkpoint::ServerState> resumed_;  // --resume: the state the run goes on from
  std::unique_ptr<runlog::RunFolder> folder_;
  runner::EpisodeRecorder recorder_;
  std::vector<double> round_trip_us_;
  protocol::RoundTripHistogram round_trip_histogram_;  // the same round trips, for railsan/server_status
  Clock::time_point last_status_{};
  std::uint32_t status_episode_ = 0, status_step_ = 0;  // of the last frame published
  std::uint64_t agents_lost_ = 0;
  std::uint64_t steps_with_missing_actions_ = 0;
  std::uint64_t steps_played_ = 0;
  std::string policy_label_ = "none";
  std::set<std::uint32_t> played_;                                  // episodes played (main thread)
  std::set<std::pair<std::uint32_t, std::uint32_t>> telemetry_seen_;  // (episode, agent)
  std::vector<std::uint32_t> last_team_;
  std::uint32_t last_episode_ = 0;
  std::uint64_t telemetry_rejected_ = 0;
  std::atomic<std::uint64_t> telemetry_refused_{0};  // by the telemetry reader's guard (a Fast DDS thread)
  int episodes_done_ = 0;
  std::map<std::string, std::uint64_t> counters_;  // persisted with the state
  app::Heartbeat heartbeat_{opt_.heartbeat};
  std::string status_ = "starting";  // what the heartbeat says
  mutable std::mutex wifi_mutex_;
  WifiState wifi_;  // --crowd wifi: what railsan-wifi sent and what became of it
  std::unique_ptr<runlog::TelemetryFile> telemetry_;
};

}  // namespace railsan::server
