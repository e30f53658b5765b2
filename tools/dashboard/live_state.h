#pragma once
// What railsan-dashboard knows of the run it watches, built only from samples off the wire (no
// DDS here: main.cpp hands the decoded samples in, tests can feed them directly). Every on_* call
// may come from any thread; readers take a consistent snapshot. Memory is bounded: one map, the
// newest frame, one wake image, and capped histories of episodes, telemetry and agents.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "protocol/messages.h"
#include "protocol/server_status.h"

namespace railsan::dashboard {

// Caps of the histories the page plots (the oldest entries go first).
inline constexpr std::size_t kMaxEpisodes = 2000;
inline constexpr std::size_t kMaxTelemetry = 8000;
inline constexpr std::size_t kMaxAgents = 512;
inline constexpr std::size_t kTrailCells = 24;  // a robot's recent cells drawn as its trail

struct RobotView {
  std::uint32_t agent_id = 0;
  sim::Cell cell;
  int footprint_radius_cells = 1;
  std::uint32_t result_step = 0;  // the step of its last result (0: none yet this episode)
  double reward = 0.0;            // Eq. (2) in that step
  double episode_return = 0.0;    // its rewards summed over the episode up to that step (the server's sum)
  std::deque<sim::Cell> trail;
};

struct AgentView {
  std::string policy;
  std::string owner;  // participant key
  bool alive = true;
};

struct EpisodeView {
  std::uint32_t episode = 0, steps = 0;
  bool reached_goal = false;
  double clean_fraction = 0.0, priority_left = 0.0, total_reward = 0.0;
};

class LiveState {
 public:
  explicit LiveState(double clean_threshold);

  // ---- samples in ----
  // A new map is a new run: everything of the previous one is forgotten.
  void on_map(const protocol::StationMapSample& map);
  void on_frame(protocol::HeatmapFrame frame);
  void on_result(const protocol::AgentResult& result);
  void on_control(const protocol::EpisodeControl& control);
  void on_hello(const protocol::AgentHello& hello, const std::string& owner);
  void on_participant_lost(const std::string& owner);
  void on_telemetry(const protocol::AgentTelemetry& telemetry);
  void on_status(const protocol::ServerStatus& status);

  // ---- views out ----
  // Bumped on every change; wait_for_change blocks until it passes `seen` or `until`.
  std::uint64_t version() const;
  std::uint64_t wait_for_change(std::uint64_t seen, std::chrono::steady_clock::time_point until) const;
  // /api/state and each event. with_grid adds the heatmap, the wakes and the free mask (8-bit,
  // base64) for the page; with_history the finished episodes and the telemetry.
  nlohmann::json state_json(bool with_grid, bool with_history) const;
  // Bumped when an episode ends or telemetry arrives.
  std::uint64_t history_version() const;
  // /metrics: Prometheus text exposition 0.0.4.
  std::string metrics_text() const;
  // /frame.png; empty before the first map.
  std::vector<std::uint8_t> frame_png(int cell_px) const;
  // Samples refused (of another run, before a map, not fitting the map), by topic.
  std::map<std::string, std::uint64_t> refused() const;
  // Shutdown: every waiter returns at once, and wait_for_change no longer waits.
  void close();

 private:
  void changed();  // with mutex_ held
  void refuse(const char* topic);
  nlohmann::json state_locked(bool with_grid, bool with_history) const;
  void history_json(nlohmann::json& s) const;
  void grid_json(nlohmann::json& s) const;

  const double clean_threshold_;
  mutable std::mutex mutex_;
  mutable std::condition_variable cv_;
  std::uint64_t version_ = 0, history_version_ = 0;
  bool closed_ = false;
  std::uint32_t run_id_ = 0;
  std::shared_ptr<const sim::StationMap> map_;
  std::optional<protocol::HeatmapFrame> frame_;
  cv::Mat1f priority_;  // the newest frame's, dequantized
  cv::Mat1b wake_;      // 0: not cleaned this episode, k + 1: cleaned last by robot index k
  std::uint32_t episode_ = 0, max_steps_ = 0;
  std::uint64_t seed_ = 0;
  bool run_ended_ = false;
  std::vector<RobotView> robots_;                  // by robot index
  std::map<std::uint32_t, std::size_t> index_of_;  // agent id -> robot index
  std::map<std::uint32_t, AgentView> agents_;
  std::uint64_t agents_lost_ = 0;
  std::deque<EpisodeView> episodes_;
  std::deque<protocol::AgentTelemetry> telemetry_;
  std::optional<protocol::ServerStatus> status_;
  std::map<std::string, std::uint64_t> refused_;
};

}  // namespace railsan::dashboard
