#pragma once
// The game as a multi-agent environment (the `railsan` Python module binds it, python/): one
// episode of common/sim with every robot's observation encoded as the shipped learners encode it
// (common/dqn's encoders, over the priority map as it crosses the wire), a global view for
// centralised training, and the same picture the run folders' frames have. No rule of the world is
// written here: a step is sim::Episode::step, a picture render::render_frame. No Python, no DDS.
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "dqn/encoder.h"
#include "nn/layers.h"
#include "sim/episode.h"

namespace railsan::env {

// What a robot observes: the `fast` learners' two-scale window around it ("window"), or the
// paper's full-map state s, x ("full").
enum class ObservationKind { window, full };
// "window" or "full"; throws std::invalid_argument naming the allowed ones.
ObservationKind observation_kind(std::string_view name);
std::string_view name_of(ObservationKind kind);

struct EnvSpec {
  std::shared_ptr<const sim::StationMap> map;
  sim::SimConfig config;
  int robots = 4;
  ObservationKind observation = ObservationKind::window;
  std::vector<sim::RobotBody> bodies;  // one per robot; empty: the paper's robots
};

// The largest team an environment takes (the command line's --robots range).
inline constexpr int kMaxRobots = 254;

// Throws std::invalid_argument naming what is wrong: no map, robots outside 1..kMaxRobots or more
// than the map's free cells, bodies of the wrong count or out of range, a config out of range.
void validate(const EnvSpec& spec);

class EnvCore {
 public:
  explicit EnvCore(EnvSpec spec);  // validate(spec)
  EnvCore(const EnvCore&) = delete;
  EnvCore& operator=(const EnvCore&) = delete;

  // A new episode from this seed (the seed of sim::Episode: `railsan run --seed S` plays episode
  // e from sim::episode_seed(S, e)).
  void reset(std::uint64_t seed);
  // One action index per robot, each 0..7 (sim/actions.h's order). Throws std::invalid_argument
  // naming the robot and the value, std::logic_error before reset() or once the episode is over;
  // the episode is unchanged then.
  const sim::StepOutcome& step(std::span<const int> actions);

  bool started() const { return episode_.has_value(); }
  bool done() const { return episode_ && episode_->done(); }
  // Throws std::logic_error before the first reset().
  const sim::Episode& episode() const;
  // How many episodes reset() has begun (policies bound to the environment restart on a change).
  std::uint64_t episode_serial() const { return serial_; }

  const EnvSpec& spec() const { return spec_; }
  int robots() const { return spec_.robots; }
  nn::Shape observation_shape() const { return encoders_.front()->shape(); }
  std::size_t observation_size() const { return observation_shape().size(); }
  // Every robot's observation, robot after robot: robots() * observation_size() floats.
  void observations(float* out) const;
  // The global view: 3 x rows x cols floats — the priority map as the robots receive it, the free
  // cells (1) and obstacles (0), and how many robots stand on each cell.
  nn::Shape state_shape() const { return {3, spec_.map->rows(), spec_.map->cols()}; }
  void state(float* out) const;
  // The run folders' frame picture of the current state (BGR).
  cv::Mat3b render(int cell_px) const;

 private:
  EnvSpec spec_;
  std::vector<std::unique_ptr<dqn::Encoder>> encoders_;  // "full": one per robot (a footprint each); "window": one
  std::optional<sim::Episode> episode_;
  sim::StepOutcome last_;
  std::uint64_t serial_ = 0;
};

}  // namespace railsan::env
