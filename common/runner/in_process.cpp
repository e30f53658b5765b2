#include "runner/in_process.h"

#include <algorithm>
#include <cmath>

#include "config/config_io.h"
#include "dqn/dqn_policy.h"
#include "policy/policy.h"
#include "protocol/codec.h"
#include "runner/recorder.h"
#include "sim/rng.h"

namespace railsan::runner {

std::uint64_t episode_seed(std::uint64_t run_seed, int episode) {
  return sim::derive_seed(run_seed, static_cast<std::uint64_t>(episode));
}

std::uint64_t agent_seed(std::uint64_t episode_seed_value, int agent) {
  return sim::derive_seed(episode_seed_value, 1'000'000 + static_cast<std::uint64_t>(agent));
}

std::unique_ptr<policy::Policy> make_robot_policy(const std::string& name, std::shared_ptr<const sim::StationMap> map,
                                                  int footprint_radius_cells, std::uint64_t seed,
                                                  const std::string& dqn_preset) {
  if (name == "dqn") {
    return std::make_unique<dqn::DqnPolicy>(dqn::preset(dqn_preset), std::move(map), footprint_radius_cells, seed);
  }
  const std::vector<std::string> names = robot_policy_names();
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    std::string known;
    for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
    throw std::invalid_argument("unknown policy '" + name + "' (available: " + known + ")");
  }
  return policy::make_policy(name);
}

std::vector<std::string> robot_policy_names() {
  std::vector<std::string> names = policy::policy_names();
  names.push_back("dqn");
  return names;
}

std::uint64_t learner_seed(std::uint64_t first_episode_seed, std::uint32_t agent_id) {
  return sim::derive_seed(first_episode_seed, 3'000'000 + static_cast<std::uint64_t>(agent_id));
}

int footprint_of(const RunOptions& options, int robot) {
  return options.bodies.empty() ? options.config.cleaning.footprint_radius_cells
                                : options.bodies.at(static_cast<std::size_t>(robot)).footprint_radius_cells;
}

std::vector<sim::Action> act_all(const sim::Episode& episode, std::vector<std::unique_ptr<policy::Policy>>& policies) {
  const cv::Mat1f observed = protocol::observed_priority(episode.priority());
  std::vector<sim::Action> actions(policies.size());
  for (std::size_t k = 0; k < policies.size(); ++k) {
    const sim::RobotBody& body = episode.bodies()[k];
    actions[k] = policies[k]->act({observed, episode.map(), episode.robots()[k], body.footprint_radius_cells,
                                   episode.steps_taken(), static_cast<int>(k), episode.robots(), body.speed_cells});
  }
  return actions;
}

RunResult run_in_process(const RunOptions& opt, runlog::RunFolder* folder,
                         const std::function<void(const Progress&)>& on_step, const std::atomic<bool>* stop) {
  std::vector<std::unique_ptr<policy::Policy>> policies;
  for (int k = 0; k < opt.robots; ++k) {
    policies.push_back(make_robot_policy(opt.policy, opt.map, footprint_of(opt, k),
                                         learner_seed(episode_seed(opt.seed, 1), static_cast<std::uint32_t>(k)),
                                         opt.dqn_preset));
  }
  return run_in_process(opt, folder, on_step, stop, policies);
}

RunResult run_in_process(const RunOptions& opt, runlog::RunFolder* folder,
                         const std::function<void(const Progress&)>& on_step, const std::atomic<bool>* stop,
                         std::vector<std::unique_ptr<policy::Policy>>& policies) {
  if (policies.size() != static_cast<std::size_t>(opt.robots)) {
    throw std::invalid_argument("run_in_process: one policy per robot is needed");
  }
  RunResult result;
  EpisodeRecorder recorder(folder, opt.frame_every_steps, opt.cell_px);

  for (int e = 1; e <= opt.episodes; ++e) {
    const std::uint64_t seed = episode_seed(opt.seed, e);
    if (!opt.bodies.empty() && opt.bodies.size() != static_cast<std::size_t>(opt.robots)) {
      throw std::invalid_argument("run_in_process: one body per robot is needed");
    }
    sim::Episode episode = opt.bodies.empty() ? sim::Episode(opt.map, opt.config, opt.robots, seed)
                                              : sim::Episode(opt.map, opt.config, opt.bodies, seed);
    for (int k = 0; k < opt.robots; ++k) policies[k]->reset(agent_seed(seed, k));
    recorder.begin(e, episode);
    while (!episode.done()) {
      const std::vector<sim::Action> chosen = act_all(episode, policies);
      const std::vector<std::optional<sim::Action>> actions(chosen.begin(), chosen.end());
      const sim::StepOutcome out = episode.step(actions);
      for (int k = 0; k < opt.robots; ++k) policies[k]->feedback(out.robots[k].reward, out.done);
      recorder.record_step(episode, out, actions);
      if (on_step) {
        on_step({e, opt.episodes, out.step, opt.config.episode.max_steps, out.metrics.clean_fraction,
                 recorder.total_reward()});
      }
      if (stop && stop->load()) {
        result.interrupted = true;
        break;
      }
    }
    if (result.interrupted) break;  // a half-played episode is not a result
    const runlog::EpisodeRow row = recorder.finish(episode, opt.policy);
    result.episodes.push_back(row);
  }
  return result;
}

namespace {
nlohmann::json mean_std(const std::vector<double>& v) {
  if (v.empty()) return {{"mean", nullptr}, {"std", nullptr}, {"n", 0}};
  double mean = 0.0;
  for (double x : v) mean += x;
  mean /= static_cast<double>(v.size());
  double var = 0.0;
  for (double x : v) var += (x - mean) * (x - mean);
  const double sd = v.size() > 1 ? std::sqrt(var / static_cast<double>(v.size() - 1)) : 0.0;
  return {{"mean", mean}, {"std", sd}, {"n", v.size()}};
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
