#include "sim/episode.h"

#include <algorithm>
#include <stdexcept>

#include <fmt/format.h>

namespace railsan::sim {
namespace {
constexpr std::uint64_t kClusterStream = 0;
constexpr std::uint64_t kStartStream = 1;

std::shared_ptr<const StationMap> checked(std::shared_ptr<const StationMap> map, const SimConfig& config) {
  require_valid(config);
  if (!map) throw std::invalid_argument("no station map");
  return map;
}
}  // namespace

std::vector<Cell> random_start_cells(const StationMap& map, int robots, base::Rng& rng) {
  if (robots < 0) throw std::invalid_argument("the number of robots must be >= 0");
  if (static_cast<std::size_t>(robots) > map.free_cells()) {
    throw std::invalid_argument(
        fmt::format("{} robots do not fit on {} free cell{}", robots, map.free_cells(), map.free_cells() == 1 ? "" : "s"));
  }
  std::vector<Cell> cells;
  while (static_cast<int>(cells.size()) < robots) {
    const Cell c{static_cast<int>(rng.below(static_cast<std::uint64_t>(map.rows()))),
                 static_cast<int>(rng.below(static_cast<std::uint64_t>(map.cols())))};
    if (map.is_free(c) && std::find(cells.begin(), cells.end(), c) == cells.end()) cells.push_back(c);
  }
  return cells;
}

void validate_body(const RobotBody& body, int robot) {
  if (body.footprint_radius_cells < 0 || body.footprint_radius_cells > kMaxFootprintRadius) {
    throw std::invalid_argument(fmt::format("robot {}: footprint radius {} is outside 0..{}", robot,
                                            body.footprint_radius_cells, kMaxFootprintRadius));
  }
  if (body.speed_cells < 1 || body.speed_cells > kMaxSpeedCells) {
    throw std::invalid_argument(
        fmt::format("robot {}: speed {} is outside 1..{} cells per step", robot, body.speed_cells, kMaxSpeedCells));
  }
}

namespace {
std::vector<Cell> random_starts(const std::shared_ptr<const StationMap>& map, int robots, std::uint64_t seed) {
  if (!map) throw std::invalid_argument("no station map");
  base::Rng rng(base::derive_seed(seed, kStartStream));
  return random_start_cells(*map, robots, rng);
}
}  // namespace

Episode::Episode(std::shared_ptr<const StationMap> map, const SimConfig& config, int robots,
                 std::uint64_t seed)
    : Episode(map, config, random_starts(map, robots, seed), {}, seed) {}

Episode::Episode(std::shared_ptr<const StationMap> map, const SimConfig& config, std::vector<Cell> starts,
                 std::uint64_t seed)
    : Episode(std::move(map), config, std::move(starts), {}, seed) {}

Episode::Episode(std::shared_ptr<const StationMap> map, const SimConfig& config, std::vector<RobotBody> bodies,
                 std::uint64_t seed)
    // `bodies` is copied, not moved: the starts read its size, and arguments are evaluated in any order.
    : Episode(map, config, random_starts(map, static_cast<int>(bodies.size()), seed), bodies, seed) {}

Episode::Episode(std::shared_ptr<const StationMap> map, const SimConfig& config, std::vector<Cell> starts,
                 std::vector<RobotBody> bodies, std::uint64_t seed)
    : map_(checked(std::move(map), config)),
      config_(config),
      seed_(seed),
      kernel_(spreading_kernel(config.spreading.sigma_cells)),
      crowd_(*map_, config, base::derive_seed(seed, kClusterStream)),
      priority_(map_->rows(), map_->cols(), 0.0f),
      wake_(map_->rows(), map_->cols(), static_cast<unsigned char>(0)),
      robots_(std::move(starts)),
      bodies_(std::move(bodies)),
      paths_(robots_.size()),
      free_cells_(map_->free_cells()) {
  if (robots_.size() > 254) throw std::invalid_argument("at most 254 robots per episode");
  if (bodies_.empty()) bodies_.assign(robots_.size(), RobotBody{config.cleaning.footprint_radius_cells, 1});
  if (bodies_.size() != robots_.size()) {
    throw std::invalid_argument(fmt::format("{} bodies for {} robots", bodies_.size(), robots_.size()));
  }
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    validate_body(bodies_[i], static_cast<int>(i));
    if (!map_->is_free(robots_[i])) {
      throw std::invalid_argument(fmt::format("robot {} starts on ({}, {}), which is not a free cell", i,
                                              robots_[i].row, robots_[i].col));
    }
  }
  crowd_.deposit_start(priority_, *map_);
  finish_step_bookkeeping();
}

EpisodeSnapshot Episode::snapshot() const {
  return {seed_, step_, robots_, bodies_, priority_.clone(), wake_.clone(), crowd_.state(), done_, reached_goal_};
}

namespace {
// The parts of a snapshot that are checked before an Episode is built from it.
void validate_team_and_step(const StationMap& map, const SimConfig& config, const EpisodeSnapshot& s) {
  if (s.robots.size() != s.bodies.size()) {
    throw std::invalid_argument(fmt::format("the snapshot has {} robots but {} bodies", s.robots.size(), s.bodies.size()));
  }
  for (std::size_t i = 0; i < s.robots.size(); ++i) {
    validate_body(s.bodies[i], static_cast<int>(i));
    const Cell c = s.robots[i];
    if (!map.in_bounds(c)) {
      throw std::invalid_argument(
          fmt::format("robot {} is at ({}, {}), outside the {} x {} map", i, c.row, c.col, map.rows(), map.cols()));
    }
    if (!map.is_free(c)) throw std::invalid_argument(fmt::format("robot {} is at ({}, {}), an obstacle", i, c.row, c.col));
  }
  if (s.step < 0 || s.step > config.episode.max_steps) {
    throw std::invalid_argument(
        fmt::format("the snapshot is at step {}, outside 0..{} (episode.max_steps)", s.step, config.episode.max_steps));
  }
  if (s.wake.rows != map.rows() || s.wake.cols != map.cols()) {
    throw std::invalid_argument(
        fmt::format("the wake is {} x {}, the map is {} x {}", s.wake.rows, s.wake.cols, map.rows(), map.cols()));
  }
  for (int r = 0; r < s.wake.rows; ++r) {
    for (int c = 0; c < s.wake.cols; ++c) {
      const int tag = s.wake(r, c);
      if (tag > static_cast<int>(s.robots.size())) {
        throw std::invalid_argument(
            fmt::format("wake cell ({}, {}) names robot {} of a team of {}", r, c, tag - 1, s.robots.size()));
      }
      if (tag != 0 && !map.free(r, c)) {
        throw std::invalid_argument(fmt::format("wake cell ({}, {}) is an obstacle but names robot {}", r, c, tag - 1));
      }
    }
  }
}
}  // namespace

Episode Episode::restore(std::shared_ptr<const StationMap> map, const SimConfig& config, const EpisodeSnapshot& s) {
  map = checked(std::move(map), config);
  validate_team_and_step(*map, config, s);
  Episode ep(map, config, s.robots, s.bodies, s.seed);
  ep.crowd_.restore(s.crowd, *map);
  ep.restore_priority(s.priority);
  s.wake.copyTo(ep.wake_);
  ep.step_ = s.step;
  // Recomputed, not trusted: the same rule as after every step.
  ep.finish_step_bookkeeping();
  if (ep.done_ != s.done || ep.reached_goal_ != s.reached_goal) {
    throw std::invalid_argument(fmt::format(
        "the snapshot says done = {}, reached_goal = {}, but at step {} of {} with {:.4f} of the floor clean (goal {}) "
        "the episode is done = {}, reached_goal = {}: was it made under another config?",
        s.done, s.reached_goal, s.step, config.episode.max_steps, ep.metrics_.clean_fraction,
        config.episode.goal_clean_fraction, ep.done_, ep.reached_goal_));
  }
  return ep;
}

void Episode::restore_priority(const cv::Mat1f& priority) {
  if (priority.rows != map_->rows() || priority.cols != map_->cols()) {
    throw std::invalid_argument(fmt::format("heatmap is {} x {}, the map is {} x {}", priority.rows, priority.cols,
                                            map_->rows(), map_->cols()));
  }
  for (int r = 0; r < priority.rows; ++r) {
    for (int c = 0; c < priority.cols; ++c) {
      const float v = priority(r, c);
      if (!(v >= 0.0f && v <= 1.0f)) {
        throw std::invalid_argument(fmt::format("heatmap cell ({}, {}) = {} is outside [0, 1]", r, c, v));
      }
      if (v != 0.0f && !map_->free(r, c)) {
        throw std::invalid_argument(fmt::format("heatmap cell ({}, {}) is an obstacle but holds {}", r, c, v));
      }
    }
  }
  priority.copyTo(priority_);
  finish_step_bookkeeping();
}

std::size_t Episode::deposit_observed(std::span<const ObservedGroup> groups) {
  std::vector<ObservedGroup> on_floor;
  for (const ObservedGroup& g : groups)
    if (map_->is_free(g.cell)) on_floor.push_back(g);
  crowd_.deposit_at(priority_, *map_, on_floor);
  finish_step_bookkeeping();
  return on_floor.size();
}

cv::Rect Episode::footprint_of(int robot) const {
  const auto k = static_cast<std::size_t>(robot);
  return footprint_rect(robots_.at(k), bodies_.at(k).footprint_radius_cells, map_->rows(), map_->cols());
}

StepOutcome Episode::step(std::span<const Action> actions) {
  std::vector<std::optional<Action>> all(actions.begin(), actions.end());
  return step(std::span<const std::optional<Action>>(all));
}

StepOutcome Episode::step(std::span<const std::optional<Action>> actions) {
  if (done_) throw std::logic_error("step() on an episode that is over");
  if (actions.size() != robots_.size()) {
    throw std::invalid_argument(
        fmt::format("{} actions for {} robots", actions.size(), robots_.size()));
  }
  StepOutcome out;
  out.robots.resize(robots_.size());
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    out.robots[i].acted = actions[i].has_value();
    paths_[i].clear();
    if (!actions[i]) continue;
    append_move_path(*map_, robots_[i], *actions[i], bodies_[i].speed_cells, paths_[i]);
    out.robots[i].moved = !paths_[i].empty();
    if (paths_[i].empty()) paths_[i].push_back(robots_[i]);  // it cleans where it stands
    robots_[i] = paths_[i].back();
  }
  // Ascending id: a lower id cleans first, so overlapping cells are counted once, for it.
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    RobotStep& r = out.robots[i];
    r.position = robots_[i];
    if (!r.acted) continue;  // idle: no cleaning, no reward
    for (const Cell& c : paths_[i]) {
      const cv::Rect fp = footprint_rect(c, bodies_[i].footprint_radius_cells, map_->rows(), map_->cols());
      r.cp += clean_footprint(priority_, fp);
      mark_wake(fp, static_cast<unsigned char>(i + 1));
      r.cleaned = r.cleaned.empty() ? fp : (r.cleaned | fp);
    }
    r.reward = reward_for(r.cp, config_.cleaning.penalty);
  }
  ++step_;
  const int psi = config_.spreading.period_steps;
  if (psi > 0 && step_ % psi == 0) spread(priority_, *map_, kernel_);
  if (crowd_.advance(*map_, step_)) crowd_.deposit_onto(priority_, *map_);
  finish_step_bookkeeping();
  out.step = step_;
  out.metrics = metrics_;
  out.done = done_;
  out.reached_goal = reached_goal_;
  return out;
}

void Episode::mark_wake(const cv::Rect& footprint, unsigned char robot_tag) {
  for (int r = footprint.y; r < footprint.y + footprint.height; ++r)
    for (int c = footprint.x; c < footprint.x + footprint.width; ++c)
      if (map_->free(r, c)) wake_(r, c) = robot_tag;
}

void Episode::finish_step_bookkeeping() {
  metrics_ = measure(priority_, free_cells_, config_.cleaning.clean_threshold);
  reached_goal_ = metrics_.clean_fraction >= config_.episode.goal_clean_fraction;
  done_ = reached_goal_ || step_ >= config_.episode.max_steps;
}

}  // namespace railsan::sim
