#include "runner/recorder.h"

#include "render/heatmap_image.h"

namespace railsan::runner {

void EpisodeRecorder::begin(int episode_index, const sim::Episode& episode) {
  episode_index_ = episode_index;
  total_reward_ = 0.0;
  robot_returns_.assign(static_cast<std::size_t>(episode.robot_count()), 0.0);
  frame(episode);
  timeline(episode, 0.0);
}

double EpisodeRecorder::record_step(const sim::Episode& episode, const sim::StepOutcome& out,
                                    std::span<const std::optional<sim::Action>> actions) {
  double team_reward = 0.0;
  for (std::size_t k = 0; k < out.robots.size(); ++k) {
    const sim::RobotStep& r = out.robots[k];
    team_reward += r.reward;
    if (k < robot_returns_.size()) robot_returns_[k] += r.reward;
    if (folder_) {
      folder_->add_step({episode_index_, out.step, static_cast<int>(k), actions[k] ? static_cast<int>(*actions[k]) : -1,
                         r.position.row, r.position.col, r.moved, r.cp, r.reward, out.metrics.clean_fraction,
                         out.metrics.priority_left, r.acted});
    }
  }
  total_reward_ += team_reward;
  timeline(episode, team_reward);
  if (out.done || (frame_every_steps_ > 0 && out.step % frame_every_steps_ == 0)) frame(episode);
  return team_reward;
}

runlog::EpisodeRow EpisodeRecorder::finish(const sim::Episode& episode, const std::string& policy_label) {
  runlog::EpisodeRow row{episode_index_, episode.seed(), episode.robot_count(), policy_label, episode.steps_taken(),
                         episode.reached_goal(), episode.metrics().clean_fraction, episode.metrics().priority_left,
                         total_reward_};
  if (folder_) folder_->add_episode(row);
  return row;
}

void EpisodeRecorder::frame(const sim::Episode& episode) const {
  if (folder_) {
    render::write_png(folder_->frame_path(episode_index_, episode.steps_taken()), render::render_frame(episode, cell_px_));
  }
}

void EpisodeRecorder::timeline(const sim::Episode& episode, double team_reward) const {
  if (folder_) {
    folder_->add_timeline({episode_index_, episode.steps_taken(), episode.metrics().clean_fraction,
                           episode.metrics().priority_left, team_reward,
                           static_cast<int>(episode.crowd().present())});
  }
}

}  // namespace railsan::runner
