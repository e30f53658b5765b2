#include "learning_curve.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <stdexcept>
#include <vector>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "plot.h"
#include "plot_script.h"
#include "render/heatmap_image.h"
#include "runlog/rows.h"

namespace railsan::cli {
namespace {
namespace fs = std::filesystem;
using plot::panel;
using plot::Series;

// The plot-free path (plot_script.h): five OpenCV panels.
void draw_with_opencv(const fs::path& dir, const std::string& png_path) {
  const auto episodes = runlog::read_episodes(dir / "episodes.csv", runlog::LastLine::may_be_cut_off).rows;
  const auto tel = runlog::read_telemetry(dir / "telemetry.csv", runlog::LastLine::may_be_cut_off).rows;
  const int width = 900, height = 190;

  Series steps{"team steps per episode", plot::colour(2), {}};
  Series clean{"", plot::colour(1), {}};
  for (const auto& e : episodes) steps.points.emplace_back(e.episode, e.steps);
  // Per robot: return; and the team means of epsilon, loss and mean Q.
  std::map<int, Series> returns;
  std::map<double, std::vector<double>> eps, loss, q;
  for (const auto& t : tel) {
    const double e = t.episode;
    const int agent = static_cast<int>(t.agent_id);
    auto [it, fresh] = returns.try_emplace(agent);
    if (fresh) it->second = {fmt::format("robot {}", agent), plot::colour(static_cast<std::size_t>(agent)), {}};
    it->second.points.emplace_back(e, t.episode_return);
    eps[e].push_back(t.epsilon);
    loss[e].push_back(t.loss);
    q[e].push_back(t.mean_q);
  }
  auto mean_series = [](const std::string& label, cv::Scalar colour, const std::map<double, std::vector<double>>& by_episode) {
    Series s{label, colour, {}};
    for (const auto& [e, values] : by_episode) {
      double sum = 0.0;
      int n = 0;
      for (double v : values)
        if (std::isfinite(v)) sum += v, ++n;
      s.points.emplace_back(e, n ? sum / n : std::numeric_limits<double>::quiet_NaN());
    }
    return s;
  };
  std::vector<Series> robot_returns;
  for (auto& [id, s] : returns) robot_returns.push_back(s);
  std::vector<cv::Mat> panels{
      panel("steps to the goal (or the episode limit)", {steps}, width, height),
      panel("episode return per robot", robot_returns, width, height),
      panel("exploration", {mean_series("epsilon (team mean)", plot::colour(3), eps)}, width, height),
      panel("learning", {mean_series("Huber loss (team mean)", plot::colour(0), loss)}, width, height),
      panel("values", {mean_series("mean Q of the last batch (team mean)", plot::colour(4), q)}, width, height)};
  cv::Mat out;
  cv::vconcat(panels, out);
  render::write_png(png_path, out);
}

}  // namespace

// An interrupted run is plotted too: a row it was killed in the middle of writing is left out.
void write_learning_curve(const std::string& run_dir, const std::string& png_path) {
  const fs::path dir(run_dir);
  if (!fs::exists(dir / "telemetry.csv")) throw std::runtime_error(fmt::format("{} has no telemetry.csv", run_dir));
  if (plot::drawn_by_matplotlib({"learning-curve", run_dir, "--out", png_path}, "learning curve")) return;
  draw_with_opencv(dir, png_path);
}

}  // namespace railsan::cli
