#include "mapgen/station_generator.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "base/rng.h"

namespace railsan::mapgen {
namespace {

[[noreturn]] void refuse(const std::string& message) { throw std::invalid_argument(message); }

void check_range(const char* name, const std::optional<int>& value, int lo, int hi) {
  if (value && (*value < lo || *value > hi)) refuse(fmt::format("{} {} is outside {}..{}", name, *value, lo, hi));
}

// A uniform integer in [lo, hi].
int draw(base::Rng& rng, int lo, int hi) { return lo + static_cast<int>(rng.below(static_cast<std::uint64_t>(hi - lo + 1))); }

// Every parameter of one layout: the spec's overrides, or the draws from the seed.
struct Plan {
  int rows = 0, cols = 0;
  int platform_rows = 0, walkway_rows = 0, gallery_rows = 0;  // zone heights
  int platforms = 0, track_width = 0;
  int pillar_size = 0, pillar_spacing = 0, pillar_row_spacings = 0;
  int gate_width = 0, gate_spacing = 0;
  int shops = 0, shop_aisle = 0, shop_depth = 0, shop_passage = 0;
  int kiosks = 0, inner_walls = 0;
  bool flip_vertical = false, flip_horizontal = false;
  int interior() const { return cols - 2; }
  int gate_row() const { return platform_rows + walkway_rows + 1; }
  int gallery_top() const { return rows - 1 - gallery_rows; }  // the first row below the concourse
};

// `count` blocks of at least `min_width` cells side by side in `interior` cells with `gap` cells
// between neighbours: the widest gap up to `gap` that fits, or -1 when not even `min_gap` does.
int fitting_gap(int interior, int count, int gap, int min_width, int min_gap) {
  if (count <= 1) return count * min_width <= interior ? gap : -1;
  const int widest = (interior - min_width * count) / (count - 1);
  return widest >= min_gap ? std::min(gap, widest) : -1;
}

// Platforms and tracks: a platform floor is at least 3 cells wide. An unset track width narrows
// to make the asked platforms fit.
void fit_platforms(const StationSpec& spec, int track_drawn, int pitch_drawn, Plan& plan) {
  const int w = plan.interior();
  plan.track_width = spec.track_width.value_or(track_drawn);
  plan.platforms = spec.platforms.value_or(std::max(2, (w + plan.track_width) / pitch_drawn));
  const int gap = fitting_gap(w, plan.platforms, plan.track_width, 3, spec.track_width ? plan.track_width : 1);
  if (gap < 0) {
    refuse(spec.track_width
               ? fmt::format("platforms {} with track-width {} do not fit in {} columns (a platform is at least 3 "
                             "cells wide)", plan.platforms, plan.track_width, plan.cols)
               : fmt::format("platforms {}: at most {} fit in {} columns (a platform is at least 3 cells wide, a "
                             "track at least 1)", plan.platforms, (w + 1) / 4, plan.cols));
  }
  plan.track_width = gap;
}

// Shops: `shops` blocks a row, each at least 3 cells wide, aisles of at least 1 between them.
void fit_shops(const StationSpec& spec, int pitch_drawn, int aisle_drawn, Plan& plan) {
  const int w = plan.interior();
  plan.shops = spec.shops.value_or(std::max(1, w / pitch_drawn));
  plan.shop_aisle = aisle_drawn;
  if (plan.shops == 0) return;
  const int pitch = w / plan.shops;
  if (pitch < 4) refuse(fmt::format("shops {}: at most {} fit in a row of {} columns", plan.shops, w / 4, plan.cols));
  plan.shop_aisle = std::min(aisle_drawn, pitch - 3);
}

// The parameters in a fixed order of draws; each override replaces its draw without skipping it.
Plan draw_plan(const StationSpec& spec, base::Rng& rng) {
  Plan p;
  p.rows = spec.rows;
  p.cols = spec.cols;
  p.platform_rows = std::max(8, static_cast<int>(std::lround(spec.rows * (0.08 + 0.06 * rng.uniform01()))));
  p.walkway_rows = draw(rng, 2, 3);
  p.gallery_rows = std::max(8, static_cast<int>(std::lround(spec.rows * (0.16 + 0.06 * rng.uniform01()))));
  const int track = draw(rng, 2, 4);
  const int platform_pitch = draw(rng, 8, 13);
  fit_platforms(spec, track, platform_pitch, p);

  const int pillar_size = draw(rng, 2, 3);
  const int pillar_spacing = draw(rng, 12, 18);
  p.pillar_row_spacings = draw(rng, 2, 3);
  p.pillar_spacing = spec.pillar_spacing.value_or(pillar_spacing);
  p.pillar_size = spec.pillar_size.value_or(std::min(pillar_size, p.pillar_spacing - 2));
  if (p.pillar_spacing < p.pillar_size + 2) {
    refuse(fmt::format("pillar-spacing {} must be at least pillar-size {} + 2 (a passage between pillars)",
                       p.pillar_spacing, p.pillar_size));
  }

  const int gate_width = draw(rng, 2, 4);
  const int gate_extra = draw(rng, 3, 8);
  p.gate_width = spec.gate_width.value_or(gate_width);
  p.gate_spacing = spec.gate_spacing.value_or(p.gate_width + gate_extra);
  if (!spec.gate_width) p.gate_width = std::min(p.gate_width, p.gate_spacing - 1);
  if (p.gate_spacing <= p.gate_width) {
    refuse(fmt::format("gate-spacing {} must exceed gate-width {} (a gate post between openings)", p.gate_spacing,
                       p.gate_width));
  }

  const int shop_pitch = draw(rng, 18, 28);
  const int shop_aisle = draw(rng, 3, 5);
  const int shop_depth = draw(rng, 6, 8 + spec.rows / 25);
  const int shop_passage = draw(rng, 4, 7);
  fit_shops(spec, shop_pitch, shop_aisle, p);
  p.shop_depth = std::min(shop_depth, p.gallery_rows - 3);
  p.shop_passage = shop_passage;

  const int cells_per_kiosk = draw(rng, 800, 1500);
  const int concourse_cells = (p.gallery_top() - p.gate_row() - 1) * p.interior();
  p.kiosks = spec.kiosks.value_or(std::clamp(concourse_cells / cells_per_kiosk, 1, 80));
  const int inner_walls = draw(rng, 0, 2);
  p.inner_walls = spec.inner_walls.value_or(inner_walls);
  p.flip_vertical = rng.bernoulli(0.5);
  p.flip_horizontal = rng.bernoulli(0.5);
  return p;
}

// The grid being built: 1 = free.
class Floor {
 public:
  Floor(int rows, int cols) : free_(rows, cols, static_cast<unsigned char>(1)) {}
  void set(int row, int col, int height, int width, bool free) {
    const cv::Rect r = cv::Rect(col, row, width, height) & cv::Rect(0, 0, free_.cols, free_.rows);
    if (r.area() > 0) free_(r).setTo(free ? 1 : 0);
  }
  // Whether the block grown by `margin` on every side lies inside the walls and is all free.
  bool clear(int row, int col, int height, int width, int margin) const {
    const cv::Rect r(col - margin, row - margin, width + 2 * margin, height + 2 * margin);
    if (r.x < 1 || r.y < 1 || r.x + r.width > free_.cols - 1 || r.y + r.height > free_.rows - 1) return false;
    return cv::countNonZero(free_(r)) == r.area();
  }
  cv::Mat1b& mask() { return free_; }

 private:
  cv::Mat1b free_;
};

void build_platforms(const Plan& p, base::Rng& rng, Floor& floor, StationFeatures& f) {
  const int floors = p.interior() - (p.platforms - 1) * p.track_width;
  int col = 1;
  for (int i = 0; i < p.platforms; ++i) {
    col += floors / p.platforms + (i < floors % p.platforms ? 1 : 0);
    if (i == p.platforms - 1) break;
    floor.set(1, col, p.platform_rows, p.track_width, false);  // a track bed, hanging from the top wall
    if (p.platform_rows >= 16 && rng.bernoulli(0.3)) {
      floor.set(1 + p.platform_rows / 3 + draw(rng, 0, p.platform_rows / 3 - 1), col, 2, p.track_width, true);
      ++f.crossings;
    }
    col += p.track_width;
  }
  f.platforms = p.platforms;
  f.track_width = p.track_width;
}

void build_gates(const Plan& p, base::Rng& rng, Floor& floor, StationFeatures& f) {
  const int row = p.gate_row();
  floor.set(row, 1, 1, p.interior(), false);
  const int first = 1 + draw(rng, 0, std::min(p.gate_spacing, p.interior() - p.gate_width) - 1);
  for (int col = first; col <= p.cols - 2; col += p.gate_spacing) {
    floor.set(row, col, 1, std::min(p.gate_width, p.cols - 1 - col), true);
    ++f.gate_openings;
  }
  f.gate_width = p.gate_width;
  f.gate_spacing = p.gate_spacing;
}

// The bottom row of shops stands against the bottom wall; free-standing rows of the same shops
// stack above it, shop_passage apart, as far as the gallery reaches.
void build_shops(const Plan& p, Floor& floor, StationFeatures& f) {
  if (p.shops == 0) return;
  const int pitch = p.interior() / p.shops;
  const int left = 1 + (p.interior() - pitch * p.shops) / 2 + (p.shop_aisle + 1) / 2;
  const int width = pitch - p.shop_aisle;
  const int bottom_row = p.rows - 1 - p.shop_depth;
  for (int i = 0; i < p.shops; ++i) {
    floor.set(bottom_row, left + i * pitch, p.shop_depth, width, false);
    ++f.shops;
  }
  const int step = p.shop_passage + p.shop_depth;
  for (int row = bottom_row - step; row > p.gallery_top(); row -= step) {
    for (int i = 0; i < p.shops; ++i) {
      if (!floor.clear(row, left + i * pitch, p.shop_depth, width, 1)) continue;
      floor.set(row, left + i * pitch, p.shop_depth, width, false);
      ++f.shops;
    }
  }
}

// Walls from a side wall a quarter to under half across the concourse, each with a 3-cell doorway,
// two cells clear of anything else.
void build_inner_walls(const Plan& p, base::Rng& rng, Floor& floor, StationFeatures& f) {
  const int top = p.gate_row() + 4, bottom = p.gallery_top() - 5;
  for (int tries = 0; tries < 10 * p.inner_walls && f.inner_walls < p.inner_walls && top <= bottom; ++tries) {
    const int row = draw(rng, top, bottom);
    const bool from_left = rng.bernoulli(0.5);
    const int length = static_cast<int>(std::lround(p.interior() * (0.25 + 0.2 * rng.uniform01())));
    const int door = draw(rng, 2, length - 5);
    const int col = from_left ? 1 : p.cols - 1 - length;
    if (!floor.clear(row - 2, col, 5, length, 0)) continue;
    floor.set(row, col, 1, length, false);
    floor.set(row, from_left ? col + door : col + length - door - 3, 1, 3, true);
    ++f.inner_walls;
  }
}

// Rows of pillars (colonnades) centred in the concourse: pillar_spacing apart within a row, rows
// 2..3 spacings apart, so that open floor lies between them; a pillar goes only where a free
// ring surrounds it.
void build_pillars(const Plan& p, Floor& floor, StationFeatures& f) {
  const int size = p.pillar_size, step = p.pillar_spacing, row_step = p.pillar_spacing * p.pillar_row_spacings;
  const int top = p.gate_row() + 3, bottom = p.gallery_top() - 2;  // rows [top, bottom)
  const int left = 3, right = p.cols - 3;
  if (bottom - top < size || right - left < size) return;
  const int n_rows = (bottom - top - size) / row_step + 1, n_cols = (right - left - size) / step + 1;
  const int row0 = top + (bottom - top - size - (n_rows - 1) * row_step) / 2;
  const int col0 = left + (right - left - size - (n_cols - 1) * step) / 2;
  for (int i = 0; i < n_rows; ++i) {
    for (int j = 0; j < n_cols; ++j) {
      if (!floor.clear(row0 + i * row_step, col0 + j * step, size, size, 1)) continue;
      floor.set(row0 + i * row_step, col0 + j * step, size, size, false);
      ++f.pillars;
    }
  }
  f.pillar_size = size;
  f.pillar_spacing = step;
}

// Kiosks, and on larger maps stair wells and information islands: free-standing blocks of
// 2..5 + rows/20 by 3..8 + cols/15 cells, two cells clear of anything else.
void build_kiosks(const Plan& p, base::Rng& rng, Floor& floor, StationFeatures& f) {
  const int top = p.gate_row() + 3, bottom = p.gallery_top() - 3;  // a kiosk ends above `bottom`
  for (int tries = 0; tries < 40 * p.kiosks && f.kiosks < p.kiosks; ++tries) {
    const int height = draw(rng, 2, 5 + p.rows / 20), width = draw(rng, 3, 8 + p.cols / 15);
    if (bottom - height < top) return;
    const int row = draw(rng, top, bottom - height), col = draw(rng, 3, p.cols - 4 - width);
    if (!floor.clear(row, col, height, width, 2)) continue;
    floor.set(row, col, height, width, false);
    ++f.kiosks;
  }
}

// Keeps the largest 4-connected free region (the lowest label on a tie) and fills the rest.
int fill_pockets(cv::Mat1b& free) {
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(free, labels, stats, centroids, 4, CV_32S);
  int keep = 1;
  for (int l = 2; l < n; ++l) {
    if (stats.at<int>(l, cv::CC_STAT_AREA) > stats.at<int>(keep, cv::CC_STAT_AREA)) keep = l;
  }
  int filled = 0;
  for (int r = 0; r < free.rows; ++r) {
    for (int c = 0; c < free.cols; ++c) {
      const int l = labels.at<int>(r, c);
      if (l != 0 && l != keep) {
        free(r, c) = 0;
        ++filled;
      }
    }
  }
  return filled;
}

GeneratedStation build(const StationSpec& spec, int attempt) {
  base::Rng rng(base::derive_seed(spec.seed, static_cast<std::uint64_t>(attempt)));
  const Plan plan = draw_plan(spec, rng);
  GeneratedStation out;
  StationFeatures& f = out.features;
  Floor floor(spec.rows, spec.cols);
  floor.set(0, 0, 1, spec.cols, false);
  floor.set(spec.rows - 1, 0, 1, spec.cols, false);
  floor.set(0, 0, spec.rows, 1, false);
  floor.set(0, spec.cols - 1, spec.rows, 1, false);
  build_platforms(plan, rng, floor, f);
  build_gates(plan, rng, floor, f);
  build_shops(plan, floor, f);
  build_inner_walls(plan, rng, floor, f);
  build_pillars(plan, floor, f);
  build_kiosks(plan, rng, floor, f);
  if (plan.flip_vertical) cv::flip(floor.mask(), floor.mask(), 0);
  if (plan.flip_horizontal) cv::flip(floor.mask(), floor.mask(), 1);
  f.platforms_at_top = !plan.flip_vertical;
  f.mirrored = plan.flip_horizontal;
  f.filled_cells = fill_pockets(floor.mask());
  f.attempt = attempt;
  f.free_fraction = static_cast<double>(cv::countNonZero(floor.mask())) / (spec.rows * spec.cols);
  out.map.free = floor.mask();
  out.map.resolution_m = spec.resolution_m;
  out.map.name = spec.name;
  return out;
}

}  // namespace

const std::vector<LayoutParameter>& layout_parameters() {
  static const std::vector<LayoutParameter> table{
      {"platforms", &StationSpec::platforms, 1, 40, "platforms side by side, each at least 3 cells wide",
       "(interior width + track width) / 8..13, at least 2"},
      {"track-width", &StationSpec::track_width, 1, 10, "cells of track bed (obstacle) between two platforms",
       "2..4, narrowed when the platforms asked for need it"},
      {"pillar-size", &StationSpec::pillar_size, 1, 6, "side of a square pillar, cells", "2..3"},
      {"pillar-spacing", &StationSpec::pillar_spacing, 3, 60,
       "cells between pillar centres in a row (at least pillar-size + 2); rows are 2..3 spacings apart", "12..18"},
      {"gate-width", &StationSpec::gate_width, 1, 20, "cells of one opening in the ticket-gate line", "2..4"},
      {"gate-spacing", &StationSpec::gate_spacing, 2, 100,
       "cells from one gate opening to the next (above gate-width)", "gate-width + 3..8"},
      {"shops", &StationSpec::shops, 0, 40, "shop blocks a row in the gallery", "interior width / 18..28, at least 1"},
      {"kiosks", &StationSpec::kiosks, 0, 100, "free-standing blocks in the concourse: kiosks, stair wells (as many as fit)",
       "concourse cells / 800..1500, 1..80"},
      {"inner-walls", &StationSpec::inner_walls, 0, 6, "walls with a doorway from a side wall (as many as fit)", "0..2"},
  };
  return table;
}

void validate(const StationSpec& spec) {
  check_range("rows", spec.rows, kMinSide, kMaxSide);
  check_range("cols", spec.cols, kMinSide, kMaxSide);
  if (!(spec.resolution_m > 0.0 && spec.resolution_m <= 10.0)) {
    refuse(fmt::format("resolution {} m/cell is outside (0, 10]", spec.resolution_m));
  }
  for (const LayoutParameter& p : layout_parameters()) check_range(p.name, spec.*p.field, p.min, p.max);
}

GeneratedStation generate_station(const StationSpec& spec) {
  validate(spec);
  double last = 0.0;
  for (int attempt = 0; attempt < kMaxAttempts; ++attempt) {
    GeneratedStation station = build(spec, attempt);
    last = station.features.free_fraction;
    if (last >= kMinFreeFraction && last <= kMaxFreeFraction) return station;
  }
  refuse(fmt::format("no layout of seed {} has a free fraction within {}..{} after {} attempts (the last: {:.3f}); "
                     "fewer or smaller obstacles (pillar-spacing, pillar-size, shops, kiosks) or more "
                     "(the opposite) bring it into range",
                     spec.seed, kMinFreeFraction, kMaxFreeFraction, kMaxAttempts, last));
}

}  // namespace railsan::mapgen
