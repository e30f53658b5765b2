#include "render/heatmap_image.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace railsan::render {
namespace {
const cv::Vec3b kObstacle(0, 0, 0);
const cv::Vec3b kCleanFloor(48, 48, 48);

cv::Vec3b blend(const cv::Vec3b& a, const cv::Vec3b& b, double t) {
  cv::Vec3b out;
  for (int i = 0; i < 3; ++i) out[i] = cv::saturate_cast<unsigned char>(a[i] * (1.0 - t) + b[i] * t);
  return out;
}
}  // namespace

cv::Vec3b priority_colour(float priority) {
  // A square-root ramp: most of a spreading map sits at 0.05..0.3, which a linear ramp shows as one
  // dark red. Dark red -> red up to priority 0.25, red -> yellow from 0.25 to 1.
  const double t = std::sqrt(std::clamp(static_cast<double>(priority), 0.0, 1.0));
  const double red = std::min(255.0, 90.0 + 330.0 * t);
  const double green = std::max(0.0, 510.0 * (t - 0.5));
  return {0, cv::saturate_cast<unsigned char>(green), cv::saturate_cast<unsigned char>(red)};
}

cv::Vec3b robot_colour(int robot) {
  static const std::array<cv::Vec3b, 10> palette{{
      {255, 255, 0},    // cyan
      {80, 220, 60},    // green
      {255, 120, 40},   // blue
      {230, 60, 230},   // magenta
      {255, 255, 255},  // white
      {200, 120, 150},  // violet
      {170, 170, 40},   // teal
      {180, 160, 255},  // pink
      {120, 255, 190},  // mint
      {255, 200, 150},  // light blue
  }};
  return palette[static_cast<std::size_t>(robot) % palette.size()];
}

cv::Mat3b render_frame(const FrameInput& in, int cell_px) {
  cv::Mat3b cells(in.priority.rows, in.priority.cols);
  for (int r = 0; r < cells.rows; ++r) {
    for (int c = 0; c < cells.cols; ++c) {
      const float s = in.priority(r, c);
      cv::Vec3b colour = kObstacle;
      if (in.free(r, c)) {
        if (s > in.clean_threshold) {
          colour = priority_colour(s);
        } else if (in.wake(r, c)) {
          colour = blend(kCleanFloor, robot_colour(in.wake(r, c) - 1), 0.35);
        } else {
          colour = kCleanFloor;
        }
      }
      cells(r, c) = colour;
    }
  }
  cv::Mat3b image;
  cv::resize(cells, image, cv::Size(), cell_px, cell_px, cv::INTER_NEAREST);
  for (std::size_t k = 0; k < in.robots.size(); ++k) {
    const cv::Point centre(in.robots[k].col * cell_px + cell_px / 2, in.robots[k].row * cell_px + cell_px / 2);
    const int radius = std::max(2, cell_px + cell_px / 2);
    const cv::Vec3b col = robot_colour(static_cast<int>(k));
    cv::circle(image, centre, radius, cv::Scalar(col[0], col[1], col[2]), cv::FILLED, cv::LINE_AA);
    cv::circle(image, centre, radius, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  return image;
}

cv::Mat3b render_frame(const sim::Episode& episode, int cell_px) {
  return render_frame(FrameInput{episode.priority(), episode.map().free, episode.wake(), episode.robots(),
                                 episode.config().cleaning.clean_threshold},
                      cell_px);
}

cv::Mat3b with_caption(const cv::Mat3b& image, const std::string& caption) {
  const int strip = 26;
  cv::Mat3b out(image.rows + strip, image.cols, cv::Vec3b(0, 0, 0));
  image.copyTo(out(cv::Rect(0, strip, image.cols, image.rows)));
  cv::putText(out, caption, cv::Point(6, 18), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  return out;
}

cv::Mat3b side_by_side(const std::vector<cv::Mat3b>& images, const std::vector<std::string>& captions) {
  if (images.empty() || images.size() != captions.size()) {
    throw std::invalid_argument("side_by_side needs one caption per image and at least one image");
  }
  const int gap = 6;
  std::vector<cv::Mat3b> parts;
  for (std::size_t i = 0; i < images.size(); ++i) {
    if (i) parts.push_back(cv::Mat3b(images[0].rows + 26, gap, cv::Vec3b(255, 255, 255)));
    if (images[i].rows != images[0].rows) throw std::invalid_argument("side_by_side needs images of one height");
    parts.push_back(with_caption(images[i], captions[i]));
  }
  cv::Mat3b out;
  cv::hconcat(parts, out);
  return out;
}

void write_png(const std::filesystem::path& path, const cv::Mat& image, int compression) {
  bool ok = false;
  try {
    ok = cv::imwrite(path.string(), image, {cv::IMWRITE_PNG_COMPRESSION, compression});
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path.string() + ": cannot write PNG (" + e.err + ")");
  }
  if (!ok) throw std::runtime_error(path.string() + ": cannot write PNG");
}

}  // namespace railsan::render
