#include "robot_learner.h"

#include <filesystem>
#include <limits>
#include <stdexcept>
#include <string>
#include <system_error>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "checkpoint/checkpoint.h"
#include "dqn/dqn_policy.h"
#include "protocol/codec.h"
#include "runner/policies.h"
#include "sim/seeds.h"

namespace railsan::agent {

RobotPolicy RobotLearner::make(const PolicyRequest& request) {
  footprint_radius_ = request.footprint_radius_cells;
  RobotPolicy made{runner::make_robot_policy(opt_.policy, request.map, request.footprint_radius_cells,
                                             sim::learner_seed(request.first_episode_seed, opt_.id), opt_.dqn_preset)};
  dqn_ = dynamic_cast<dqn::DqnPolicy*>(made.policy.get());
  made.fixed_footprint = dqn_ != nullptr;
  load(*request.map);
  return made;
}

void RobotLearner::load(const sim::StationMap& map) {
  if (!dqn_) return;
  if (opt_.eval) dqn_->set_learning(false);
  if (opt_.load_dir.empty()) return;
  const auto file = checkpoint::agent_checkpoint(opt_.load_dir, opt_.id);
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) {
    if (opt_.eval) throw std::runtime_error(fmt::format("evaluation needs a checkpoint, and {} does not exist", file.string()));
    spdlog::info("agent {}: no checkpoint at {}; starting a new learner", opt_.id, file.string());
    return;
  }
  const checkpoint::Provenance p = checkpoint::load(file, dqn_->learner(), footprint_radius_);
  episodes_before_ = p.episodes;
  std::string replay_note;
  const auto replay = checkpoint::agent_replay(opt_.load_dir, opt_.id);
  if (!opt_.eval && std::filesystem::exists(replay, ec)) {
    checkpoint::load_replay(replay, dqn_->learner().replay(), map.rows(), map.cols());
    replay_note = fmt::format(", replay of {} transitions", dqn_->learner().replay().size());
  }
  if (p.map_hash != protocol::map_hash(map)) {
    spdlog::warn("agent {}: {} was trained on station '{}' ({} x {}), not this one; it still loads (the network sees "
                 "a window, not the whole map)", opt_.id, file.string(), p.station, p.map_rows, p.map_cols);
  }
  spdlog::info("agent {}: loaded {} ({} episodes, {} transitions, {} training steps{}){}", opt_.id, file.string(),
               p.episodes, dqn_->learner().env_steps(), dqn_->learner().train_steps(), replay_note,
               opt_.eval ? "; evaluating: greedy, no learning" : "");
}

void RobotLearner::save(const SaveCheckpoint& request, const sim::StationMap* map) {
  if (!dqn_ || opt_.save_dir.empty() || !dqn_->learning() || !map) return;
  const checkpoint::Provenance p = checkpoint::provenance_for(opt_.id, *map, episodes_before_ + request.episodes_played);
  const auto file = checkpoint::agent_checkpoint(opt_.save_dir, opt_.id);
  checkpoint::save(file, dqn_->learner(), footprint_radius_, p);
  const bool with_replay = request.final && opt_.save_replay;
  if (with_replay) {
    checkpoint::save_replay(checkpoint::agent_replay(opt_.save_dir, opt_.id), dqn_->learner().replay(), map->rows(),
                            map->cols());
  }
  spdlog::info("agent {}: saved {} after {} episode(s){}", opt_.id, file.string(), p.episodes,
               with_replay ? " with its replay" : "");
}

void RobotLearner::report(protocol::AgentTelemetry& t) const {
  constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
  if (!dqn_) {
    t.loss = t.mean_q = t.epsilon = kNone;
    t.env_steps = t.train_steps = 0;
    return;
  }
  const dqn::DqnLearner& l = dqn_->learner();
  const bool trained = l.train_steps() > 0;
  t.loss = trained ? l.last_loss() : kNone;
  t.mean_q = trained ? l.last_mean_q() : kNone;
  t.epsilon = dqn_->learning() ? l.epsilon() : 0.0;
  t.env_steps = static_cast<std::uint64_t>(l.env_steps());
  t.train_steps = static_cast<std::uint64_t>(l.train_steps());
}

}  // namespace railsan::agent
