#include "env/env_core.h"

#include <stdexcept>

#include <fmt/format.h>

#include "dqn/learner.h"
#include "protocol/codec.h"
#include "render/heatmap_image.h"

namespace railsan::env {

ObservationKind observation_kind(std::string_view name) {
  if (name == "window") return ObservationKind::window;
  if (name == "full") return ObservationKind::full;
  throw std::invalid_argument(fmt::format("observation '{}' is not one of: window, full", name));
}

std::string_view name_of(ObservationKind kind) { return kind == ObservationKind::window ? "window" : "full"; }

void validate(const EnvSpec& spec) {
  if (!spec.map) throw std::invalid_argument("the environment has no station map");
  if (spec.robots < 1 || spec.robots > kMaxRobots) {
    throw std::invalid_argument(fmt::format("robots = {} is outside 1..{}", spec.robots, kMaxRobots));
  }
  if (static_cast<std::size_t>(spec.robots) > spec.map->free_cells()) {
    throw std::invalid_argument(fmt::format("robots = {}: the station '{}' has only {} free cell{}", spec.robots,
                                            spec.map->name, spec.map->free_cells(),
                                            spec.map->free_cells() == 1 ? "" : "s"));
  }
  if (!spec.bodies.empty() && spec.bodies.size() != static_cast<std::size_t>(spec.robots)) {
    throw std::invalid_argument(
        fmt::format("{} robot bodies for {} robots: give one per robot, or none", spec.bodies.size(), spec.robots));
  }
  for (std::size_t k = 0; k < spec.bodies.size(); ++k) sim::validate_body(spec.bodies[k], static_cast<int>(k));
  sim::require_valid(spec.config);
}

namespace {

int footprint_of(const EnvSpec& spec, int robot) {
  return spec.bodies.empty() ? spec.config.cleaning.footprint_radius_cells
                             : spec.bodies[static_cast<std::size_t>(robot)].footprint_radius_cells;
}

}  // namespace

EnvCore::EnvCore(EnvSpec spec) : spec_(std::move(spec)) {
  validate(spec_);
  // The encoders of the learners that see this: `fast` (the window) and `paper` (the full state).
  // The window does not depend on the robot (its footprint is not in it): one encoder serves the
  // team and does the frame's share of the work once a step (dqn::Encoder::encode_many).
  const dqn::DqnConfig learner = spec_.observation == ObservationKind::window ? dqn::fast_preset() : dqn::paper_preset();
  const int encoders = spec_.observation == ObservationKind::window ? 1 : spec_.robots;
  for (int k = 0; k < encoders; ++k) encoders_.push_back(dqn::build_encoder(learner, spec_.map, footprint_of(spec_, k)));
}

void EnvCore::reset(std::uint64_t seed) {
  episode_.reset();
  episode_.emplace(spec_.bodies.empty() ? sim::Episode(spec_.map, spec_.config, spec_.robots, seed)
                                        : sim::Episode(spec_.map, spec_.config, spec_.bodies, seed));
  last_ = {};
  ++serial_;
}

const sim::Episode& EnvCore::episode() const {
  if (!episode_) throw std::logic_error("no episode yet: call reset() first");
  return *episode_;
}

const sim::StepOutcome& EnvCore::step(std::span<const int> actions) {
  if (!episode_) throw std::logic_error("step() before reset(): call reset() first");
  if (episode_->done()) {
    throw std::logic_error(fmt::format("the episode is over (after step {}, {}): call reset() for a new one",
                                       episode_->steps_taken(),
                                       episode_->reached_goal() ? "the station is clean" : "the step limit"));
  }
  if (actions.size() != static_cast<std::size_t>(spec_.robots)) {
    throw std::invalid_argument(fmt::format("{} actions for {} robots", actions.size(), spec_.robots));
  }
  std::vector<sim::Action> moves(actions.size());
  for (std::size_t k = 0; k < actions.size(); ++k) {
    const auto a = sim::action_from_index(actions[k]);
    if (!a) throw std::invalid_argument(fmt::format("robot_{}: action {} is outside 0..7", k, actions[k]));
    moves[k] = *a;
  }
  last_ = episode_->step(moves);
  return last_;
}

void EnvCore::observations(float* out) const {
  const sim::Episode& e = episode();
  // What a robot receives: the 16-bit heatmap frame (protocol/codec.h), as the learners store it.
  const auto wire = std::make_shared<const std::vector<std::uint16_t>>(protocol::quantize_priority(e.priority()));
  std::vector<dqn::RawObservation> raws;
  raws.reserve(static_cast<std::size_t>(spec_.robots));
  for (const sim::Cell& at : e.robots()) raws.push_back({wire, at, {}});
  if (encoders_.size() == 1) {
    encoders_.front()->encode_many(raws, out);
    return;
  }
  const std::size_t size = observation_size();
  for (std::size_t k = 0; k < raws.size(); ++k) encoders_[k]->encode(raws[k], out + k * size);
}

void EnvCore::state(float* out) const {
  const sim::Episode& e = episode();
  const int rows = spec_.map->rows(), cols = spec_.map->cols();
  const std::size_t plane = static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols);
  // The priority exactly as the window encoder dequantizes the frame a robot receives.
  const cv::Mat1f received = protocol::dequantize_priority(protocol::quantize_priority(e.priority()), rows, cols);
  for (std::size_t i = 0; i < plane; ++i) out[i] = received(static_cast<int>(i / cols), static_cast<int>(i % cols));
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      out[plane + static_cast<std::size_t>(r) * cols + c] = spec_.map->free(r, c) != 0 ? 1.0f : 0.0f;
      out[2 * plane + static_cast<std::size_t>(r) * cols + c] = 0.0f;
    }
  }
  for (const sim::Cell& at : e.robots()) out[2 * plane + static_cast<std::size_t>(at.row) * cols + at.col] += 1.0f;
}

cv::Mat3b EnvCore::render(int cell_px) const { return render::render_frame(episode(), cell_px); }

}  // namespace railsan::env
