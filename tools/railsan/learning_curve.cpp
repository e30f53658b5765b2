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
#include "render/heatmap_image.h"

namespace railsan::cli {
namespace {
namespace fs = std::filesystem;
using plot::number;
using plot::panel;
using plot::read_columns;
using plot::Series;

}  // namespace

void write_learning_curve(const std::string& run_dir, const std::string& png_path) {
  const fs::path dir(run_dir);
  if (!fs::exists(dir / "telemetry.csv")) throw std::runtime_error(fmt::format("{} has no telemetry.csv", run_dir));
  const auto episodes = read_columns(dir / "episodes.csv");
  const auto tel = read_columns(dir / "telemetry.csv");
  const int width = 900, height = 190;

  Series steps{"team steps per episode", plot::colour(2), {}};
  Series clean{"", plot::colour(1), {}};
  for (std::size_t i = 0; i < episodes.at("episode").size(); ++i) {
    steps.points.emplace_back(number(episodes.at("episode")[i]), number(episodes.at("steps")[i]));
  }
  // Per robot: return; and the team means of epsilon, loss and mean Q.
  std::map<int, Series> returns;
  std::map<double, std::vector<double>> eps, loss, q;
  for (std::size_t i = 0; i < tel.at("episode").size(); ++i) {
    const double e = number(tel.at("episode")[i]);
    const int agent = static_cast<int>(number(tel.at("agent_id")[i]));
    auto [it, fresh] = returns.try_emplace(agent);
    if (fresh) it->second = {fmt::format("robot {}", agent), plot::colour(static_cast<std::size_t>(agent)), {}};
    it->second.points.emplace_back(e, number(tel.at("episode_return")[i]));
    eps[e].push_back(number(tel.at("epsilon")[i]));
    loss[e].push_back(number(tel.at("loss")[i]));
    q[e].push_back(number(tel.at("mean_q")[i]));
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

}  // namespace railsan::cli
