#pragma once
// Small line charts for the pictures railsan writes next to its results
// (learning curves, experiment plots). OpenCV drawing; no plotting library needed.
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

namespace railsan::cli::plot {

struct Series {
  std::string label;
  cv::Scalar colour;
  std::vector<std::pair<double, double>> points;  // (x, y); non-finite y values are skipped
};

// One chart: a title with the legend beside it, a frame, the y range and the x range labelled
// (`x_label` in front of the smallest x), the series as polylines.
cv::Mat3b panel(const std::string& title, const std::vector<Series>& series, int width, int height,
                const std::string& x_label = "episode");

// The n-th colour of a fixed palette that stays readable on white (cycles after 8).
cv::Scalar colour(std::size_t n);

}  // namespace railsan::cli::plot
