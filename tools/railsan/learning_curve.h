#pragma once
// The learning-curve picture of a run folder: episodes.csv (steps and clean fraction per episode)
// and telemetry.csv (per robot: return, epsilon, loss, mean Q).
#include <string>

namespace railsan::cli {

// Drawn by tools/plot/railsan_plot.py (matplotlib), or with OpenCV where it cannot
// (plot_script.h). Throws std::runtime_error when the run folder has no telemetry to plot, or
// when RAILSAN_PLOT=matplotlib and the script failed.
void write_learning_curve(const std::string& run_dir, const std::string& png_path);

}  // namespace railsan::cli
