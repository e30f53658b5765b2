#pragma once
// The rules of the paper's world, each in exactly one function. Episode composes them; tests name
// the rule they check.
#include <cstddef>
#include <vector>

#include <opencv2/core.hpp>

#include "sim/actions.h"
#include "sim/station_map.h"

namespace railsan::sim {

// Motion: one cell in the action's direction; a move onto an obstacle or off the map leaves the
// robot where it is (the paper: "no motion is performed"). Only the destination is checked, so a
// diagonal may pass between two obstacles that touch at a corner.
Cell apply_move(const StationMap& map, Cell from, Action action);

// A step's motion: up to `speed_cells` moves of apply_move, stopping at the first that leaves the
// robot where it is (the rest of the move is lost). Appends the cells entered, in order, to `path`
// (none: the robot did not move).
void append_move_path(const StationMap& map, Cell from, Action action, int speed_cells, std::vector<Cell>& path);

// The x channel: the square of side 2r+1 centred on the robot, clipped to the map. Obstacle cells
// inside it belong to the footprint but always hold priority 0.
cv::Rect footprint_rect(Cell centre, int radius_cells, int rows, int cols);

// The binary footprint matrix x (rows x cols, 1 inside the footprint) of Sec. 2.
cv::Mat1b footprint_mask(Cell centre, int radius_cells, int rows, int cols);

// Eq. (1): cp = sum of s(j,l) x(j,l) over the footprint, taken before cleaning.
double cumulative_priority(const cv::Mat1f& priority, const cv::Rect& footprint);

// Cleaning: sets the footprint's priority to 0 and returns Eq. (1) of what was there.
double clean_footprint(cv::Mat1f& priority, const cv::Rect& footprint);

// Eq. (2): r = cp if cp > 0, otherwise the penalty.
double reward_for(double cp, double penalty);

// Spreading: one convolution with the normalised Gaussian kernel (zero outside the map: the map's
// edge is a wall), then obstacle cells back to 0. Priorities stay in [0, 1].
void spread(cv::Mat1f& priority, const StationMap& map, const cv::Mat1f& kernel_1d);

// The 1-D Gaussian N(0, sigma^2) kernel for spread(), truncated at 3 sigma and normalised to sum 1.
cv::Mat1f spreading_kernel(double sigma_cells);

// A cluster's deposit: peak * exp(-d^2 / (2 sigma^2)) for d <= radius, 0 beyond. Returned as a
// square stamp of side 2*floor(radius)+1.
cv::Mat1f cluster_stamp(double peak, double sigma_cells, double radius_cells);

// Deposits a stamp centred on a cell: each cell keeps the larger of its priority and the stamp's
// value (contamination saturates at the maximum; it does not add up past 1). Obstacle cells stay 0.
void deposit(cv::Mat1f& priority, const StationMap& map, const cv::Mat1f& stamp, Cell centre);

// Deposits an observed group of people: each free cell gains scale * the stamp's value, capped at
// 1, so contamination accumulates where groups pass often and a bigger group leaves more.
// Obstacle cells stay 0.
void deposit_adding(cv::Mat1f& priority, const StationMap& map, const cv::Mat1f& stamp, double scale, Cell centre);

// Clean: a free cell whose priority is at most the threshold.
bool is_clean(float priority, double clean_threshold);

struct Metrics {
  std::size_t free_cells = 0;
  std::size_t clean_cells = 0;
  double clean_fraction = 1.0;  // clean_cells / free_cells
  double priority_left = 0.0;   // sum of priority over the map (obstacles hold 0)
};

Metrics measure(const cv::Mat1f& priority, std::size_t free_cells, double clean_threshold);

}  // namespace railsan::sim
