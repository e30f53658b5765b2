#pragma once
// Turns a raw observation (the 16-bit priority map and the robot's cell) into network input.
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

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
  // Each observation as encode() writes it, one after another (obs.size() * shape().size() values).
  // An encoder whose work is partly the frame's (common/env encodes every robot of one frame) does
  // that part once for the observations that share a frame.
  virtual void encode_many(std::span<const RawObservation> obs, float* out) const;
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
// With a dirt threshold t > 0 (`fast-dirt`), two more channels show which cells still count as
// dirty (priority > t, the clean fraction's test): 1/0 at the fine scale, and at the coarse scale
// the share of each block's cells that are dirty. An average of priorities hides a few faint
// cells in a block; the share shows them, and they are what keeps an episode from its 98%.
// With teammates (`fast-mates`), two more channels (after the dirt ones) show the observation's
// mates: at the fine scale the number of teammates in each cell, at the coarse scale the number
// in each block. Teammates outside the window are not seen.
// With a global view (`fast-global`: "mean" or "max"), the whole station is pooled to a grid of the
// window's side whatever its size (each grid cell a band of rows times a band of columns), and
// three channels more (after the teammate ones) show it: the priority of each band, its mean or
// its maximum; the share of each band that is free; the robot's own band (1, else 0); and with
// teammates a fourth, how many teammates stand in each band. One network then serves any station,
// and a robot sees the dirt that is far away and who is nearer to it.
enum class GlobalView { none, mean, max };
GlobalView global_view_of(const std::string& name);  // "", "mean", "max"; std::invalid_argument otherwise

class EgocentricEncoder final : public Encoder {
 public:
  EgocentricEncoder(std::shared_ptr<const sim::StationMap> map, int half_window, int scale, double dirt_threshold = 0.0,
                    bool teammates = false, GlobalView global = GlobalView::none);
  nn::Shape shape() const override {
    return {4 + (dirt_threshold_ > 0.0 ? 2 : 0) + (teammates_ ? 2 : 0) + global_channels(), 2 * half_ + 1,
            2 * half_ + 1};
  }
  // The band of rows (cols) that grid row (col) i pools: [first, last), never empty.
  static std::pair<int, int> band(int i, int bands, int cells);
  void encode(const RawObservation& obs, float* out) const override;
  void encode_many(std::span<const RawObservation> obs, float* out) const override;

 private:
  // What every observation of one frame shares: the dequantized priority, its block averages and,
  // with a dirt threshold, the dirty cells and their share per block.
  struct Frame {
    cv::Mat1f priority, coarse, dirty, coarse_dirty, global;
  };
  int global_channels() const { return global_ == GlobalView::none ? 0 : (teammates_ ? 4 : 3); }
  cv::Mat1f pooled(const cv::Mat1f& plane, GlobalView how) const;
  Frame frame_of(const std::vector<std::uint16_t>& q) const;
  void write(const Frame& frame, const RawObservation& obs, float* out) const;

  std::shared_ptr<const sim::StationMap> map_;
  int half_, scale_;
  double dirt_threshold_;
  bool teammates_;
  cv::Mat1f coarse_free_;  // the free mask averaged over scale x scale blocks
  GlobalView global_;
  cv::Mat1f global_free_;  // the free mask's share in each band of the global grid
  std::vector<int> row_band_, col_band_;  // the (first) band of the grid that holds each row, col
};

}  // namespace railsan::dqn
