#include "dqn/encoder.h"

#include <algorithm>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "protocol/codec.h"

namespace railsan::dqn {

FullStateEncoder::FullStateEncoder(std::shared_ptr<const sim::StationMap> map, int footprint_radius_cells)
    : rows_(map->rows()), cols_(map->cols()), radius_(footprint_radius_cells) {}

void FullStateEncoder::encode(const RawObservation& obs, float* out) const {
  const auto& q = *obs.priority_q;
  const std::size_t cells = static_cast<std::size_t>(rows_) * static_cast<std::size_t>(cols_);
  if (q.size() != cells) throw std::invalid_argument("observation does not match the map size");
  for (std::size_t i = 0; i < cells; ++i) out[i] = static_cast<float>(q[i] / protocol::kPriorityScale);
  float* mask = out + cells;
  std::fill(mask, mask + cells, 0.0f);
  for (int r = std::max(0, obs.cell.row - radius_); r <= std::min(rows_ - 1, obs.cell.row + radius_); ++r)
    for (int c = std::max(0, obs.cell.col - radius_); c <= std::min(cols_ - 1, obs.cell.col + radius_); ++c)
      mask[static_cast<std::size_t>(r) * cols_ + c] = 1.0f;
}

GlobalView global_view_of(const std::string& name) {
  if (name.empty()) return GlobalView::none;
  if (name == "mean") return GlobalView::mean;
  if (name == "max") return GlobalView::max;
  throw std::invalid_argument("global view '" + name + "' is not one of: (none), mean, max");
}

std::pair<int, int> EgocentricEncoder::band(int i, int bands, int cells) {
  const int first = static_cast<int>(static_cast<long>(i) * cells / bands);
  const int last = static_cast<int>(static_cast<long>(i + 1) * cells / bands);
  // Fewer cells than bands: a band of one cell, shared with its neighbours.
  return {std::min(first, cells - 1), std::max(last, std::min(first, cells - 1) + 1)};
}

cv::Mat1f EgocentricEncoder::pooled(const cv::Mat1f& plane, GlobalView how) const {
  const int side = 2 * half_ + 1;
  cv::Mat1f out(side, side);
  for (int i = 0; i < side; ++i) {
    const auto [r0, r1] = band(i, side, plane.rows);
    for (int j = 0; j < side; ++j) {
      const auto [c0, c1] = band(j, side, plane.cols);
      double sum = 0.0;
      float max = 0.0f;
      for (int r = r0; r < r1; ++r) {
        const float* row = plane.ptr<float>(r);
        for (int c = c0; c < c1; ++c) {
          sum += row[c];
          max = std::max(max, row[c]);
        }
      }
      out(i, j) = how == GlobalView::max ? max : static_cast<float>(sum / ((r1 - r0) * (c1 - c0)));
    }
  }
  return out;
}

EgocentricEncoder::EgocentricEncoder(std::shared_ptr<const sim::StationMap> map, int half_window, int scale,
                                     double dirt_threshold, bool teammates, GlobalView global)
    : map_(std::move(map)),
      half_(half_window),
      scale_(scale),
      dirt_threshold_(dirt_threshold),
      teammates_(teammates),
      global_(global) {
  if (half_window < 1 || scale < 1) throw std::invalid_argument("egocentric window and scale must be >= 1");
  if (!(dirt_threshold >= 0.0 && dirt_threshold < 1.0)) {
    throw std::invalid_argument("egocentric dirt threshold must be in [0, 1)");
  }
  cv::Mat1f free;
  map_->free.convertTo(free, CV_32F);
  cv::resize(free, coarse_free_, cv::Size((map_->cols() + scale - 1) / scale, (map_->rows() + scale - 1) / scale), 0, 0,
             cv::INTER_AREA);
  if (global_ != GlobalView::none) {
    global_free_ = pooled(free, GlobalView::mean);
    const int side = 2 * half_ + 1;
    auto bands_of = [side](int cells) {
      std::vector<int> of(static_cast<std::size_t>(cells), -1);
      for (int i = 0; i < side; ++i) {
        const auto [first, last] = band(i, side, cells);
        for (int k = first; k < last; ++k)
          if (of[static_cast<std::size_t>(k)] < 0) of[static_cast<std::size_t>(k)] = i;
      }
      return of;
    };
    row_band_ = bands_of(map_->rows());
    col_band_ = bands_of(map_->cols());
  }
}

void Encoder::encode_many(std::span<const RawObservation> obs, float* out) const {
  const std::size_t size = shape().size();
  for (std::size_t k = 0; k < obs.size(); ++k) encode(obs[k], out + k * size);
}

EgocentricEncoder::Frame EgocentricEncoder::frame_of(const std::vector<std::uint16_t>& q) const {
  const int rows = map_->rows(), cols = map_->cols();
  if (q.size() != static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols)) {
    throw std::invalid_argument("observation does not match the map size");
  }
  Frame f;
  f.priority = protocol::dequantize_priority(q, rows, cols);
  cv::resize(f.priority, f.coarse, coarse_free_.size(), 0, 0, cv::INTER_AREA);
  if (dirt_threshold_ > 0.0) {
    cv::threshold(f.priority, f.dirty, dirt_threshold_, 1.0, cv::THRESH_BINARY);  // 1 where priority > t
    cv::resize(f.dirty, f.coarse_dirty, coarse_free_.size(), 0, 0, cv::INTER_AREA);
  }
  if (global_ != GlobalView::none) f.global = pooled(f.priority, global_);
  return f;
}

void EgocentricEncoder::encode(const RawObservation& obs, float* out) const { write(frame_of(*obs.priority_q), obs, out); }

void EgocentricEncoder::encode_many(std::span<const RawObservation> obs, float* out) const {
  const std::size_t size = shape().size();
  std::size_t k = 0;
  while (k < obs.size()) {
    // A run of observations of the same frame: its shared part once.
    std::size_t end = k + 1;
    while (end < obs.size() && obs[end].priority_q == obs[k].priority_q) ++end;
    const Frame frame = frame_of(*obs[k].priority_q);
    for (; k < end; ++k) write(frame, obs[k], out + k * size);
  }
}

void EgocentricEncoder::write(const Frame& frame, const RawObservation& obs, float* out) const {
  const int rows = map_->rows(), cols = map_->cols();
  const cv::Mat1f& priority = frame.priority;
  const cv::Mat1f& coarse = frame.coarse;
  const cv::Mat1f& dirty = frame.dirty;
  const cv::Mat1f& coarse_dirty = frame.coarse_dirty;
  const int side = 2 * half_ + 1;
  const std::size_t plane = static_cast<std::size_t>(side) * side;
  float* fine_p = out;
  float* fine_free = out + plane;
  float* coarse_p = out + 2 * plane;
  float* coarse_f = out + 3 * plane;
  const int cr = obs.cell.row / scale_, cc = obs.cell.col / scale_;
  float* fine_dirty = dirt_threshold_ > 0.0 ? out + 4 * plane : nullptr;
  float* coarse_d = dirt_threshold_ > 0.0 ? out + 5 * plane : nullptr;
  for (int i = 0; i < side; ++i) {
    for (int j = 0; j < side; ++j) {
      const std::size_t k = static_cast<std::size_t>(i) * side + j;
      const int r = obs.cell.row - half_ + i, c = obs.cell.col - half_ + j;
      const bool inside = r >= 0 && c >= 0 && r < rows && c < cols;
      fine_p[k] = inside ? priority(r, c) : 0.0f;
      fine_free[k] = inside ? static_cast<float>(map_->free(r, c)) : 0.0f;
      const int R = cr - half_ + i, C = cc - half_ + j;
      const bool coarse_inside = R >= 0 && C >= 0 && R < coarse.rows && C < coarse.cols;
      coarse_p[k] = coarse_inside ? coarse(R, C) : 0.0f;
      coarse_f[k] = coarse_inside ? coarse_free_(R, C) : 0.0f;
      if (fine_dirty != nullptr) {
        fine_dirty[k] = inside ? dirty(r, c) : 0.0f;
        coarse_d[k] = coarse_inside ? coarse_dirty(R, C) : 0.0f;
      }
    }
  }
  if (teammates_) {
    float* fine_m = out + (dirt_threshold_ > 0.0 ? 6 : 4) * plane;
    float* coarse_m = fine_m + plane;
    std::fill(fine_m, fine_m + 2 * plane, 0.0f);
    for (const sim::Cell& m : obs.mates) {
      const int i = m.row - obs.cell.row + half_, j = m.col - obs.cell.col + half_;
      if (i >= 0 && j >= 0 && i < side && j < side) fine_m[static_cast<std::size_t>(i) * side + j] += 1.0f;
      const int I = m.row / scale_ - cr + half_, J = m.col / scale_ - cc + half_;
      if (I >= 0 && J >= 0 && I < side && J < side) coarse_m[static_cast<std::size_t>(I) * side + J] += 1.0f;
    }
  }
  if (global_ == GlobalView::none) return;
  float* global_p = out + (4 + (dirt_threshold_ > 0.0 ? 2 : 0) + (teammates_ ? 2 : 0)) * plane;
  float* global_f = global_p + plane;
  float* global_self = global_f + plane;
  std::copy(frame.global.begin(), frame.global.end(), global_p);
  std::copy(global_free_.begin(), global_free_.end(), global_f);
  // Adds 1 at the grid cell of a station cell (nothing for a cell off the map).
  auto mark = [&](float* grid, const sim::Cell& at) {
    if (at.row < 0 || at.col < 0 || at.row >= rows || at.col >= cols) return;
    grid[static_cast<std::size_t>(row_band_[static_cast<std::size_t>(at.row)]) * side +
         col_band_[static_cast<std::size_t>(at.col)]] += 1.0f;
  };
  std::fill(global_self, global_self + plane, 0.0f);
  mark(global_self, obs.cell);
  if (!teammates_) return;
  float* global_m = global_self + plane;
  std::fill(global_m, global_m + plane, 0.0f);
  for (const sim::Cell& m : obs.mates) mark(global_m, m);
}

}  // namespace railsan::dqn
