#pragma once
// Turns a raw observation (the 16-bit priority map and the robot's cell) into network input.
#include <memory>

#include <opencv2/core.hpp>

#include "dqn/replay.h"
#include "nn/layers.h"
#include "sim/station_map.h"

namespace railsan::dqn {

class Encoder {
 public:
  virtual ~Encoder() = default;
  virtual nn::Shape shape() const = 0;
  // Writes shape().size() values.
  virtual void encode(const RawObservation& obs, float* out) const = 0;
};

// The paper's state (s, x): channel 0 the priority map, channel 1 the robot's footprint mask.
class FullStateEncoder final : public Encoder {
 public:
  FullStateEncoder(std::shared_ptr<const sim::StationMap> map, int footprint_radius_cells);
  nn::Shape shape() const override { return {2, rows_, cols_}; }
  void encode(const RawObservation& obs, float* out) const override;

 private:
  int rows_, cols_, radius_;
};

// For the `fast` preset: a window of side 2h+1 centred on the robot at two scales — the cells
// around it, and the map averaged over scale x scale blocks — each as priority and free-space
// channels (outside the map: priority 0, not free). The robot is always at the centre, so the
// network need not learn where it is; the coarse view shows contamination far away.
class EgocentricEncoder final : public Encoder {
 public:
  EgocentricEncoder(std::shared_ptr<const sim::StationMap> map, int half_window, int scale);
  nn::Shape shape() const override { return {4, 2 * half_ + 1, 2 * half_ + 1}; }
  void encode(const RawObservation& obs, float* out) const override;

 private:
  std::shared_ptr<const sim::StationMap> map_;
  int half_, scale_;
  cv::Mat1f coarse_free_;  // the free mask averaged over scale x scale blocks
};

}  // namespace railsan::dqn
