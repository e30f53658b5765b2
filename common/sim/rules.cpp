#include "sim/rules.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace railsan::sim {

Cell apply_move(const StationMap& map, Cell from, Action action) {
  const Offset o = offset_of(action);
  const Cell to{from.row + o.drow, from.col + o.dcol};
  return map.is_free(to) ? to : from;
}

void append_move_path(const StationMap& map, Cell from, Action action, int speed_cells, std::vector<Cell>& path) {
  Cell at = from;
  for (int s = 0; s < speed_cells; ++s) {
    const Cell next = apply_move(map, at, action);
    if (next == at) break;
    at = next;
    path.push_back(at);
  }
}

cv::Rect footprint_rect(Cell centre, int radius_cells, int rows, int cols) {
  const int side = 2 * radius_cells + 1;
  const cv::Rect square(centre.col - radius_cells, centre.row - radius_cells, side, side);
  return square & cv::Rect(0, 0, cols, rows);
}

cv::Mat1b footprint_mask(Cell centre, int radius_cells, int rows, int cols) {
  cv::Mat1b mask(rows, cols, static_cast<unsigned char>(0));
  mask(footprint_rect(centre, radius_cells, rows, cols)).setTo(1);
  return mask;
}

double cumulative_priority(const cv::Mat1f& priority, const cv::Rect& footprint) {
  double cp = 0.0;
  for (int r = footprint.y; r < footprint.y + footprint.height; ++r) {
    const float* row = priority[r];
    for (int c = footprint.x; c < footprint.x + footprint.width; ++c) cp += row[c];
  }
  return cp;
}

double clean_footprint(cv::Mat1f& priority, const cv::Rect& footprint) {
  const double cp = cumulative_priority(priority, footprint);
  priority(footprint).setTo(0.0f);
  return cp;
}

double reward_for(double cp, double penalty) { return cp > 0.0 ? cp : penalty; }

cv::Mat1f spreading_kernel(double sigma_cells) {
  const int half = std::max(1, static_cast<int>(std::ceil(3.0 * sigma_cells)));
  cv::Mat1f kernel(2 * half + 1, 1);
  double sum = 0.0;
  for (int i = -half; i <= half; ++i) {
    const double v = std::exp(-(i * i) / (2.0 * sigma_cells * sigma_cells));
    kernel(i + half, 0) = static_cast<float>(v);
    sum += v;
  }
  kernel /= sum;
  return kernel;
}

void spread(cv::Mat1f& priority, const StationMap& map, const cv::Mat1f& kernel_1d) {
  cv::sepFilter2D(priority, priority, CV_32F, kernel_1d, kernel_1d, cv::Point(-1, -1), 0.0,
                  cv::BORDER_CONSTANT);
  // Obstacles back to 0 (they are always clean); the priority that flowed into them is gone.
  priority.setTo(0.0f, map.free == 0);
}

cv::Mat1f cluster_stamp(double peak, double sigma_cells, double radius_cells) {
  const int half = static_cast<int>(std::floor(radius_cells));
  cv::Mat1f stamp(2 * half + 1, 2 * half + 1, 0.0f);
  for (int dr = -half; dr <= half; ++dr) {
    for (int dc = -half; dc <= half; ++dc) {
      const double d2 = dr * dr + dc * dc;
      if (d2 > radius_cells * radius_cells) continue;
      stamp(dr + half, dc + half) =
          static_cast<float>(peak * std::exp(-d2 / (2.0 * sigma_cells * sigma_cells)));
    }
  }
  return stamp;
}

void deposit(cv::Mat1f& priority, const StationMap& map, const cv::Mat1f& stamp, Cell centre) {
  const int half = stamp.rows / 2;
  const cv::Rect placed(centre.col - half, centre.row - half, stamp.cols, stamp.rows);
  const cv::Rect on_map = placed & cv::Rect(0, 0, priority.cols, priority.rows);
  for (int r = on_map.y; r < on_map.y + on_map.height; ++r) {
    float* out = priority[r];
    const float* in = stamp[r - placed.y];
    const unsigned char* free = map.free[r];
    for (int c = on_map.x; c < on_map.x + on_map.width; ++c) {
      if (free[c]) out[c] = std::max(out[c], in[c - placed.x]);
    }
  }
}

void deposit_adding(cv::Mat1f& priority, const StationMap& map, const cv::Mat1f& stamp, double scale, Cell centre) {
  const int half = stamp.rows / 2;
  const cv::Rect placed(centre.col - half, centre.row - half, stamp.cols, stamp.rows);
  const cv::Rect on_map = placed & cv::Rect(0, 0, priority.cols, priority.rows);
  const auto k = static_cast<float>(scale);
  for (int r = on_map.y; r < on_map.y + on_map.height; ++r) {
    float* out = priority[r];
    const float* in = stamp[r - placed.y];
    const unsigned char* free = map.free[r];
    for (int c = on_map.x; c < on_map.x + on_map.width; ++c) {
      if (free[c]) out[c] = std::min(1.0f, out[c] + k * in[c - placed.x]);
    }
  }
}

// Compared in float, the type the heatmap holds: a cell at exactly the threshold (0.05f) is clean.
bool is_clean(float priority, double clean_threshold) { return priority <= static_cast<float>(clean_threshold); }

Metrics measure(const cv::Mat1f& priority, std::size_t free_cells, double clean_threshold) {
  // Obstacles hold 0 and so are never dirty: counting dirty cells over the whole map is exact.
  std::size_t dirty = 0;
  double mass = 0.0;
  for (int r = 0; r < priority.rows; ++r) {
    const float* row = priority[r];
    float row_mass = 0.0f;  // per-row float partial sums, added in double: fast and accurate
    for (int c = 0; c < priority.cols; ++c) {
      row_mass += row[c];
      dirty += !is_clean(row[c], clean_threshold);
    }
    mass += row_mass;
  }
  Metrics m;
  m.free_cells = free_cells;
  m.clean_cells = free_cells - std::min(dirty, free_cells);
  m.clean_fraction = free_cells ? static_cast<double>(m.clean_cells) / static_cast<double>(free_cells) : 1.0;
  m.priority_left = mass;
  return m;
}

}  // namespace railsan::sim
