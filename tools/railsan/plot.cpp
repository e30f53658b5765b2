#include "plot.h"

#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

namespace railsan::cli::plot {

cv::Mat3b panel(const std::string& title, const std::vector<Series>& series, int width, int height,
                const std::string& x_label) {
  cv::Mat3b img(height, width, cv::Vec3b(255, 255, 255));
  const int left = 70, right = 15, top = 24, bottom = 22;
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (const auto& s : series)
    for (auto [x, y] : s.points) {
      if (!std::isfinite(y)) continue;
      x0 = std::min(x0, x);
      x1 = std::max(x1, x);
      y0 = std::min(y0, y);
      y1 = std::max(y1, y);
    }
  cv::putText(img, title, {left, 16}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0}, 1, cv::LINE_AA);
  cv::rectangle(img, cv::Point(left, top), cv::Point(width - right, height - bottom), {120, 120, 120});
  if (!std::isfinite(x0)) {
    cv::putText(img, "no data", {width / 2 - 30, height / 2}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {120, 120, 120}, 1, cv::LINE_AA);
    return img;
  }
  if (x1 == x0) x1 = x0 + 1;
  // A flat series (evaluation: the loss and Q of a learner that no longer trains) gets a visible
  // range around it instead of one made of rounding noise.
  if (y1 - y0 <= 1e-6 * std::max(1.0, std::abs(y1))) {
    const double pad = std::max(0.5, 0.1 * std::abs(y1));
    y0 -= pad;
    y1 += pad;
  }
  auto px = [&](double x, double y) {
    return cv::Point(left + static_cast<int>((x - x0) / (x1 - x0) * (width - left - right)),
                     height - bottom - static_cast<int>((y - y0) / (y1 - y0) * (height - top - bottom)));
  };
  cv::putText(img, fmt::format("{:.4g}", y1), {4, top + 10}, cv::FONT_HERSHEY_SIMPLEX, 0.38, {0, 0, 0}, 1, cv::LINE_AA);
  cv::putText(img, fmt::format("{:.4g}", y0), {4, height - bottom}, cv::FONT_HERSHEY_SIMPLEX, 0.38, {0, 0, 0}, 1, cv::LINE_AA);
  cv::putText(img, fmt::format("{} {:.0f}", x_label, x0), {left, height - 6}, cv::FONT_HERSHEY_SIMPLEX, 0.38, {0, 0, 0}, 1,
              cv::LINE_AA);
  cv::putText(img, fmt::format("{:.0f}", x1), {width - right - 40, height - 6}, cv::FONT_HERSHEY_SIMPLEX, 0.38, {0, 0, 0}, 1,
              cv::LINE_AA);
  int baseline = 0;
  int legend_x = left + cv::getTextSize(title, cv::FONT_HERSHEY_SIMPLEX, 0.45, 1, &baseline).width + 24;
  for (const auto& s : series) {
    std::vector<cv::Point> line;
    for (auto [x, y] : s.points)
      if (std::isfinite(y)) line.push_back(px(x, y));
    if (line.size() > 1) cv::polylines(img, line, false, s.colour, 1, cv::LINE_AA);
    // Few points (a value per team size): each one marked, so that overlapping lines still show.
    if (line.size() <= 30)
      for (const cv::Point& p : line) cv::circle(img, p, 3, s.colour, cv::FILLED, cv::LINE_AA);
    cv::putText(img, s.label, {legend_x, 16}, cv::FONT_HERSHEY_SIMPLEX, 0.4, s.colour, 1, cv::LINE_AA);
    legend_x += 16 + cv::getTextSize(s.label, cv::FONT_HERSHEY_SIMPLEX, 0.4, 1, &baseline).width;
  }
  return img;
}

cv::Scalar colour(std::size_t n) {
  static const cv::Scalar palette[] = {{200, 60, 30}, {30, 140, 30}, {30, 60, 200}, {160, 40, 160},
                                       {20, 150, 170}, {120, 120, 20}, {60, 60, 60}, {0, 100, 255}};
  return palette[n % 8];
}

}  // namespace railsan::cli::plot
