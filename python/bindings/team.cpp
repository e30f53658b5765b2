#include "team.h"

#include <stdexcept>

#include <fmt/format.h>

#include "checkpoint/checkpoint.h"
#include "dqn/dqn_policy.h"
#include "runner/in_process.h"
#include "runner/policies.h"
#include "sim/seeds.h"

namespace railsan::py {

namespace {

int footprint_of(const env::EnvSpec& spec, int robot) {
  return spec.bodies.empty() ? spec.config.cleaning.footprint_radius_cells
                             : spec.bodies[static_cast<std::size_t>(robot)].footprint_radius_cells;
}

}  // namespace

PolicyTeam PolicyTeam::fixed(const std::string& name, const env::EnvSpec& spec) {
  const policy::PolicyKind& kind = runner::robot_policies().at(name);  // names the registered ones
  if (kind.learns) {
    throw std::invalid_argument(fmt::format(
        "policy '{}' learns from its rewards and is not a fixed policy: load a trained team with railsan.teams.load(DIR), "
        "or train one in Python (examples/python)", name));
  }
  PolicyTeam team(name, spec);
  for (int k = 0; k < spec.robots; ++k) {
    // The learner seed the in-process runner gives; a fixed policy takes its seed at every reset.
    team.policies_.push_back(runner::make_robot_policy(name, spec.map, footprint_of(spec, k), 0));
  }
  return team;
}

PolicyTeam PolicyTeam::trained(const std::filesystem::path& dir, const std::string& preset, const env::EnvSpec& spec) {
  PolicyTeam team("dqn", spec);
  const dqn::DqnConfig config = dqn::preset(preset);
  for (int k = 0; k < spec.robots; ++k) {
    auto learner = std::make_unique<dqn::DqnPolicy>(config, spec.map, footprint_of(spec, k), 0, /*learn=*/false);
    checkpoint::load(checkpoint::agent_checkpoint(dir, static_cast<std::uint32_t>(k)), learner->learner(),
                     footprint_of(spec, k));
    team.policies_.push_back(std::move(learner));
  }
  return team;
}

std::vector<int> PolicyTeam::act(const env::EnvCore& env) {
  if (env.robots() != robots()) {
    throw std::invalid_argument(fmt::format("this team has {} robots and the environment {}", robots(), env.robots()));
  }
  if (env.spec().map.get() != map_.get() &&
      (env.spec().map->rows() != map_->rows() || env.spec().map->cols() != map_->cols() ||
       cv::countNonZero(env.spec().map->free != map_->free) != 0)) {
    throw std::invalid_argument(fmt::format("this team was made for the station '{}' and the environment plays '{}'",
                                            map_->name, env.spec().map->name));
  }
  const sim::Episode& episode = env.episode();  // std::logic_error before the first reset
  if (bound_ != &env || serial_ != env.episode_serial()) {
    for (int k = 0; k < robots(); ++k) policies_[static_cast<std::size_t>(k)]->reset(sim::agent_seed(episode.seed(), k));
    bound_ = &env;
    serial_ = env.episode_serial();
  }
  const std::vector<sim::Action> chosen = runner::act_all(episode, policies_);
  std::vector<int> out;
  out.reserve(chosen.size());
  for (const sim::Action a : chosen) out.push_back(static_cast<int>(a));
  return out;
}

}  // namespace railsan::py
