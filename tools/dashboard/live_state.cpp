#include "live_state.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "protocol/codec.h"
#include "render/heatmap_image.h"

namespace railsan::dashboard {
namespace {

// RFC 4648 base64 of the page's byte grids (JSON has no binary type).
std::string base64(const std::uint8_t* data, std::size_t n) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((n + 2) / 3 * 4);
  for (std::size_t i = 0; i < n; i += 3) {
    const std::uint32_t b = (std::uint32_t{data[i]} << 16) | (i + 1 < n ? std::uint32_t{data[i + 1]} << 8 : 0) |
                            (i + 2 < n ? std::uint32_t{data[i + 2]} : 0);
    out += kAlphabet[(b >> 18) & 63];
    out += kAlphabet[(b >> 12) & 63];
    out += i + 1 < n ? kAlphabet[(b >> 6) & 63] : '=';
    out += i + 2 < n ? kAlphabet[b & 63] : '=';
  }
  return out;
}

// JSON has no NaN: a value a policy does not have is null.
nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

}  // namespace

LiveState::LiveState(double clean_threshold) : clean_threshold_(clean_threshold) {}

void LiveState::changed() {
  ++version_;
  cv_.notify_all();
}

void LiveState::refuse(const char* topic) { ++refused_[topic]; }

void LiveState::on_map(const protocol::StationMapSample& m) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (map_ && m.run_id == run_id_) return;  // the same run's map again (a repair)
  run_id_ = m.run_id;
  map_ = m.map;
  frame_.reset();
  priority_ = cv::Mat1f(map_->rows(), map_->cols(), 0.0f);
  wake_ = cv::Mat1b(map_->rows(), map_->cols(), std::uint8_t{0});
  episode_ = max_steps_ = 0;
  seed_ = 0;
  run_ended_ = false;
  robots_.clear();
  index_of_.clear();
  episodes_.clear();
  telemetry_.clear();
  status_.reset();
  agents_lost_ = 0;
  ++history_version_;
  changed();
}

void LiveState::on_frame(protocol::HeatmapFrame f) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!map_ || f.run_id != run_id_ || protocol::frame_size_error(f, *map_) ||
      protocol::frame_robots_error(f, *map_, f.robots.size())) {
    return refuse("heatmap");
  }
  if (frame_ && f.episode == frame_->episode && f.step <= frame_->step) return;  // older than what we show
  priority_ = protocol::dequantize_priority(f.priority_q, map_->rows(), map_->cols());
  for (std::size_t i = 0; i < f.robots.size() && i < robots_.size(); ++i) {
    RobotView& r = robots_[i];
    if (r.trail.empty() || !(r.trail.back() == f.robots[i])) r.trail.push_back(f.robots[i]);
    while (r.trail.size() > kTrailCells) r.trail.pop_front();
    r.cell = f.robots[i];
  }
  frame_ = std::move(f);
  changed();
}

void LiveState::on_result(const protocol::AgentResult& r) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto at = index_of_.find(r.agent_id);
  if (!map_ || r.run_id != run_id_ || r.episode != episode_ || at == index_of_.end() || !std::isfinite(r.reward) ||
      !std::isfinite(r.episode_return)) {
    return refuse("agent_result");
  }
  RobotView& robot = robots_[at->second];
  if (r.step <= robot.result_step) return;  // a repeat
  robot.result_step = r.step;
  robot.reward = r.reward;
  robot.episode_return = r.episode_return;  // the server's sum: right even when results were missed
  const cv::Rect cleaned = r.cleaned & cv::Rect(0, 0, map_->cols(), map_->rows());
  if (cleaned.area() > 0) {
    cv::Mat1b part = wake_(cleaned);
    part.setTo(static_cast<std::uint8_t>(std::min<std::size_t>(at->second + 1, 255)), map_->free(cleaned));
  }
  changed();
}

void LiveState::on_control(const protocol::EpisodeControl& c) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!map_ || c.run_id != run_id_) return refuse("episode_control");
  switch (c.event) {
    case protocol::EpisodeEvent::kStart: {
      if (c.episode < episode_) return;  // a late repeat of an earlier start (transient local history)
      if (c.episode == episode_ && !robots_.empty()) return;
      episode_ = c.episode;
      max_steps_ = c.max_steps;
      seed_ = c.seed;
      robots_.assign(c.team.size(), RobotView{});
      index_of_.clear();
      for (const protocol::TeamMember& m : c.team) {
        if (m.robot_index >= robots_.size() || !map_->in_bounds(m.start)) return refuse("episode_control");
        RobotView& r = robots_[m.robot_index];
        r.agent_id = m.agent_id;
        r.cell = m.start;
        r.footprint_radius_cells = m.body.footprint_radius_cells;
        r.trail = {m.start};
        index_of_[m.agent_id] = m.robot_index;
      }
      wake_.setTo(0);
      break;
    }
    case protocol::EpisodeEvent::kEnd: {
      const bool known = std::any_of(episodes_.begin(), episodes_.end(),
                                     [&](const EpisodeView& e) { return e.episode == c.episode; });
      if (known) return;
      episodes_.push_back({c.episode, c.steps, c.reached_goal, c.clean_fraction, c.priority_left, c.total_reward});
      std::sort(episodes_.begin(), episodes_.end(), [](const auto& a, const auto& b) { return a.episode < b.episode; });
      while (episodes_.size() > kMaxEpisodes) episodes_.pop_front();
      ++history_version_;
      break;
    }
    case protocol::EpisodeEvent::kRunEnd: run_ended_ = true; break;
    case protocol::EpisodeEvent::kUnknown: return refuse("episode_control");
  }
  changed();
}

void LiveState::on_hello(const protocol::AgentHello& h, const std::string& owner) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!protocol::valid_name(h.policy)) return refuse("agent_hello");
  if (!agents_.count(h.agent_id) && agents_.size() >= kMaxAgents) return refuse("agent_hello");
  agents_[h.agent_id] = {h.policy, owner, true};
  changed();
}

void LiveState::on_participant_lost(const std::string& owner) {
  std::lock_guard<std::mutex> lock(mutex_);
  bool any = false;
  for (auto& [id, a] : agents_) {
    if (a.owner == owner && a.alive) {
      a.alive = false;
      ++agents_lost_;
      any = true;
    }
  }
  if (any) changed();
}

void LiveState::on_telemetry(const protocol::AgentTelemetry& t) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!map_ || t.run_id != run_id_) return refuse("agent_telemetry");
  telemetry_.push_back(t);
  while (telemetry_.size() > kMaxTelemetry) telemetry_.pop_front();
  ++history_version_;
  changed();
}

void LiveState::on_status(const protocol::ServerStatus& s) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!map_ || s.run_id != run_id_ || protocol::status_error(s)) return refuse("server_status");
  status_ = s;
  changed();
}

std::uint64_t LiveState::version() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return version_;
}

std::uint64_t LiveState::wait_for_change(std::uint64_t seen, std::chrono::steady_clock::time_point until) const {
  std::unique_lock<std::mutex> lock(mutex_);
  cv_.wait_until(lock, until, [&] { return version_ != seen || closed_; });
  return version_;
}

void LiveState::close() {
  std::lock_guard<std::mutex> lock(mutex_);
  closed_ = true;
  cv_.notify_all();
}

std::uint64_t LiveState::history_version() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return history_version_;
}

std::map<std::string, std::uint64_t> LiveState::refused() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return refused_;
}

nlohmann::json LiveState::state_json(bool with_grid, bool with_history) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return state_locked(with_grid, with_history);
}

nlohmann::json LiveState::state_locked(bool with_grid, bool with_history) const {
  nlohmann::json s;
  s["version"] = version_;
  s["run_id"] = fmt::format("{:08x}", run_id_);
  s["run_ended"] = run_ended_;
  if (!map_) {
    s["map"] = nullptr;
    return s;
  }
  s["map"] = {{"name", map_->name}, {"rows", map_->rows()}, {"cols", map_->cols()},
              {"resolution_m", map_->resolution_m}};
  s["episode"] = episode_;
  s["max_steps"] = max_steps_;
  s["seed"] = seed_;
  if (frame_) {
    s["frame"] = {{"episode", frame_->episode},           {"step", frame_->step},
                  {"clean_fraction", frame_->clean_fraction}, {"priority_left", frame_->priority_left},
                  {"team_reward", frame_->team_reward},   {"total_reward", frame_->total_reward},
                  {"done", frame_->done},                 {"reached_goal", frame_->reached_goal}};
  } else {
    s["frame"] = nullptr;
  }
  nlohmann::json robots = nlohmann::json::array();
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    const RobotView& r = robots_[i];
    nlohmann::json trail = nlohmann::json::array();
    for (const sim::Cell& c : r.trail) trail.push_back({c.row, c.col});
    robots.push_back({{"index", i},
                      {"agent_id", r.agent_id},
                      {"row", r.cell.row},
                      {"col", r.cell.col},
                      {"footprint_radius_cells", r.footprint_radius_cells},
                      {"result_step", r.result_step},
                      {"reward", r.reward},
                      {"episode_return", r.episode_return},
                      {"trail", trail}});
  }
  s["robots"] = robots;
  nlohmann::json agents = nlohmann::json::array();
  int alive = 0;
  for (const auto& [id, a] : agents_) {
    agents.push_back({{"agent_id", id}, {"policy", a.policy}, {"alive", a.alive}});
    alive += a.alive ? 1 : 0;
  }
  s["agents"] = agents;
  s["agents_alive"] = alive;
  s["agents_lost"] = agents_lost_;
  if (status_) {
    nlohmann::json rejected = nlohmann::json::object();
    for (const auto& [reason, n] : status_->rejected) rejected[reason] = n;
    const protocol::RoundTripHistogram& h = status_->round_trip;
    s["server"] = {{"episode", status_->episode},
                   {"step", status_->step},
                   {"agents_alive", status_->agents_alive},
                   {"agents_lost", status_->agents_lost},
                   {"steps_played", status_->steps_played},
                   {"steps_with_missing_actions", status_->steps_with_missing_actions},
                   {"rejected", rejected},
                   {"round_trip", {{"count", h.count}, {"sum_s", h.sum_s}, {"le_s", h.bounds_s}, {"buckets", h.buckets}}}};
  } else {
    s["server"] = nullptr;
  }
  if (with_history) history_json(s);
  if (with_grid) grid_json(s);
  return s;
}

void LiveState::history_json(nlohmann::json& s) const {
  nlohmann::json episodes = nlohmann::json::array();
  for (const EpisodeView& e : episodes_) {
    episodes.push_back({{"episode", e.episode},
                        {"steps", e.steps},
                        {"reached_goal", e.reached_goal},
                        {"clean_fraction", e.clean_fraction},
                        {"priority_left", e.priority_left},
                        {"total_reward", e.total_reward}});
  }
  s["episodes"] = episodes;
  nlohmann::json telemetry = nlohmann::json::array();
  for (const protocol::AgentTelemetry& t : telemetry_) {
    telemetry.push_back({{"episode", t.episode},
                         {"agent_id", t.agent_id},
                         {"steps", t.step},
                         {"episode_return", number_or_null(t.episode_return)},
                         {"epsilon", number_or_null(t.epsilon)},
                         {"loss", number_or_null(t.loss)}});
  }
  s["telemetry"] = telemetry;
}

// Priority as 0..255 (the page colours it), the wake as robot index + 1, the free mask as 0/1.
void LiveState::grid_json(nlohmann::json& s) const {
  cv::Mat1b p8;
  priority_.convertTo(p8, CV_8U, 255.0);
  cv::Mat1b free01;
  cv::threshold(map_->free, free01, 0, 1, cv::THRESH_BINARY);
  s["grid"] = {{"priority", base64(p8.ptr(), p8.total())},
               {"wake", base64(wake_.ptr(), wake_.total())},
               {"free", base64(free01.ptr(), free01.total())},
               {"clean_threshold", clean_threshold_}};
}

std::vector<std::uint8_t> LiveState::frame_png(int cell_px) const {
  cv::Mat3b image;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!map_) return {};
    std::vector<sim::Cell> cells;
    for (const RobotView& r : robots_) cells.push_back(r.cell);
    image = render::render_frame({priority_, map_->free, wake_, cells, clean_threshold_}, cell_px);
  }
  std::vector<std::uint8_t> png;
  cv::imencode(".png", image, png, {cv::IMWRITE_PNG_COMPRESSION, 1});
  return png;
}

}  // namespace railsan::dashboard
