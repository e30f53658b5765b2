#pragma once
// Pictures of the heatmap in the style of the paper's Figure 2: obstacles black, priority from dark
// red (low) to yellow (1), clean free floor dark grey, each robot's cleaned wake tinted with its
// colour, robots as coloured discs.
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "sim/episode.h"

namespace railsan::render {

struct FrameInput {
  const cv::Mat1f& priority;
  const cv::Mat1b& free;
  const cv::Mat1b& wake;  // 0 = never cleaned, k+1 = cleaned last by robot k
  std::span<const sim::Cell> robots;
  double clean_threshold;
};

// BGR colour of a priority value in (threshold, 1].
cv::Vec3b priority_colour(float priority);
// The colour of robot k (a palette that avoids the reds and yellows of the heatmap).
cv::Vec3b robot_colour(int robot);

cv::Mat3b render_frame(const FrameInput& in, int cell_px = 4);
cv::Mat3b render_frame(const sim::Episode& episode, int cell_px = 4);

// A caption strip above the image.
cv::Mat3b with_caption(const cv::Mat3b& image, const std::string& caption);

// Images side by side (same height), each with its caption, separated by a thin gap.
cv::Mat3b side_by_side(const std::vector<cv::Mat3b>& images, const std::vector<std::string>& captions);

// Writes a PNG; throws std::runtime_error naming the file when it cannot. Compression 0..9: the
// default (OpenCV's) is fast, for frames written during a run; 9 for pictures kept in docs.
void write_png(const std::filesystem::path& path, const cv::Mat& image, int compression = 1);

}  // namespace railsan::render
