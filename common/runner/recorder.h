#pragma once
// Writes one run's episodes into a run folder as they are played: step rows, the timeline, frames
// and the episode row. Shared by the in-process runner and railsan-server, so both produce the same
// files for the same play.
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "runlog/run_folder.h"
#include "sim/episode.h"

namespace railsan::runner {

class EpisodeRecorder {
 public:
  // `folder` may be null: then only the totals are kept.
  EpisodeRecorder(runlog::RunFolder* folder, int frame_every_steps, int cell_px)
      : folder_(folder), frame_every_steps_(frame_every_steps), cell_px_(cell_px) {}

  void begin(int episode_index, const sim::Episode& episode);
  // Goes on with an episode restored from a persisted state: its rows up to now are in the folder
  // already, so nothing is written; the running totals are the ones saved with it (`robot_returns`
  // empty: each robot's counts from now).
  void resume(int episode_index, double total_reward, std::vector<double> robot_returns, int robots) {
    episode_index_ = episode_index;
    total_reward_ = total_reward;
    robot_returns_ = std::move(robot_returns);
    robot_returns_.resize(static_cast<std::size_t>(robots), 0.0);
  }
  // After every step; `actions[k]` is robot k's action (nullopt: it idled). Returns the team reward.
  double record_step(const sim::Episode& episode, const sim::StepOutcome& out,
                     std::span<const std::optional<sim::Action>> actions);
  // At the end of the episode: writes and returns its row.
  runlog::EpisodeRow finish(const sim::Episode& episode, const std::string& policy_label);

  double total_reward() const { return total_reward_; }
  // Each robot's rewards summed over the episode so far, by robot index.
  const std::vector<double>& robot_returns() const { return robot_returns_; }

 private:
  void frame(const sim::Episode& episode) const;
  void timeline(const sim::Episode& episode, double team_reward) const;

  runlog::RunFolder* folder_;
  int frame_every_steps_;
  int cell_px_;
  int episode_index_ = 0;
  double total_reward_ = 0.0;
  std::vector<double> robot_returns_;
};

}  // namespace railsan::runner
