#include "runner/summary.h"

#include "base/stats.h"
#include "config/config_io.h"

namespace railsan::runner {

namespace {
// Mean, sample std, the half-width of the mean's 95% interval (Student's t; null below two
// figures) and n.
nlohmann::json mean_std(const std::vector<double>& v) {
  if (v.empty()) return {{"mean", nullptr}, {"std", nullptr}, {"ci95", nullptr}, {"n", 0}};
  const base::Spread s = base::spread_of(v);
  return {{"mean", s.mean}, {"std", s.sd}, {"ci95", s.n > 1 ? nlohmann::json(s.ci95) : nlohmann::json(nullptr)}, {"n", s.n}};
}
}  // namespace

nlohmann::json summarize(const RunOptions& opt, const RunResult& result) {
  std::vector<double> steps, reward, clean, left, goal_steps;
  int reached = 0;
  for (const auto& r : result.episodes) {
    steps.push_back(r.steps);
    reward.push_back(r.total_reward);
    clean.push_back(r.clean_fraction);
    left.push_back(r.priority_left);
    if (r.reached_goal) {
      ++reached;
      goal_steps.push_back(r.steps);
    }
  }
  nlohmann::json j;
  j["railsan_run_format"] = 1;
  j["runtime"] = "in-process";
  j["map"] = {{"path", opt.map_path}, {"rows", opt.map->rows()}, {"cols", opt.map->cols()},
              {"resolution_m", opt.map->resolution_m}, {"free_cells", opt.map->free_cells()}};
  j["robots"] = opt.robots;
  j["policy"] = opt.policy;
  j["episodes_requested"] = opt.episodes;
  j["episodes_completed"] = result.episodes.size();
  j["interrupted"] = result.interrupted;
  j["seed"] = opt.seed;
  j["config_yaml"] = config::to_yaml(opt.config);
  j["aggregate"] = {{"reached_goal", reached},
                    {"steps", mean_std(steps)},
                    {"steps_when_goal_reached", mean_std(goal_steps)},
                    {"total_reward", mean_std(reward)},
                    {"clean_fraction", mean_std(clean)},
                    {"priority_left", mean_std(left)}};
  return j;
}

}  // namespace railsan::runner
