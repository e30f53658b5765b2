#pragma once
// The figures a person reads (learning curves, experiment figures) are drawn by
// tools/plot/railsan_plot.py with matplotlib when this machine has it; the callers keep their
// OpenCV drawing (plot.h) for when it has not. RAILSAN_PLOT chooses: unset or "auto" tries
// matplotlib and falls back, "opencv" always falls back, "matplotlib" makes a failure an error.
#include <filesystem>
#include <string>
#include <vector>

namespace railsan::cli::plot {

enum class Backend { automatic, opencv, matplotlib };

// RAILSAN_PLOT; throws std::invalid_argument naming the allowed values.
Backend backend_from_env();

// The script: RAILSAN_PLOT_SCRIPT if set, else share/railsan/railsan_plot.py beside the binary's
// folder (the build tree and the install), else the source tree's tools/plot/railsan_plot.py.
std::filesystem::path script_path();

// The interpreter: RAILSAN_PLOT_PYTHON if set, else /usr/bin/python3 (where Debian's
// python3-matplotlib is), else python3 on PATH.
std::string python();

// Runs the script with `args` ("learning-curve RUN_DIR --out PNG", "experiment DIR ..."). Returns
// true when it drew `what`; false when the caller is to draw it with OpenCV (RAILSAN_PLOT=opencv,
// or the script could not, which one warning says). With RAILSAN_PLOT=matplotlib a failure throws
// std::runtime_error with the script's own message.
bool drawn_by_matplotlib(const std::vector<std::string>& args, const std::string& what);

}  // namespace railsan::cli::plot
