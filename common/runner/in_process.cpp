#include "runner/in_process.h"

#include <stdexcept>

#include "protocol/codec.h"
#include "runner/recorder.h"
#include "sim/seeds.h"

namespace railsan::runner {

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
                                         sim::learner_seed(sim::episode_seed(opt.seed, 1), static_cast<std::uint32_t>(k)),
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
    const std::uint64_t seed = sim::episode_seed(opt.seed, e);
    if (!opt.bodies.empty() && opt.bodies.size() != static_cast<std::size_t>(opt.robots)) {
      throw std::invalid_argument("run_in_process: one body per robot is needed");
    }
    sim::Episode episode = opt.bodies.empty() ? sim::Episode(opt.map, opt.config, opt.robots, seed)
                                              : sim::Episode(opt.map, opt.config, opt.bodies, seed);
    for (int k = 0; k < opt.robots; ++k) policies[k]->reset(sim::agent_seed(seed, k));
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

}  // namespace railsan::runner
