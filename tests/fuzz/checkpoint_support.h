#pragma once
// The learner, replay buffer and map the checkpoint targets load into; make_seeds.cpp saves its
// seeds from the same ones. The network is the small preset's on a 3 x 3 window, so that a whole
// weights-only checkpoint is a seed of about 40 KB.
#include <memory>

#include "checkpoint/checkpoint.h"
#include "checkpoint/server_state.h"
#include "dqn/learner.h"
#include "fuzz_support.h"
#include "sim/episode.h"

namespace railsan::fuzz {

inline constexpr int kFootprint = 1;

inline dqn::DqnConfig learner_config() {
  dqn::DqnConfig c = dqn::small_preset();
  c.window_half = 1;
  c.window_scale = 1;
  c.replay_capacity = 16;
  return c;
}

// The run's config (its episodes have a few clusters on the small map, so they last).
inline sim::SimConfig state_config() {
  sim::SimConfig c;
  c.clusters.count = 4;
  return c;
}

inline std::unique_ptr<dqn::DqnLearner> make_learner(std::uint64_t seed = 7) {
  const dqn::DqnConfig c = learner_config();
  return std::make_unique<dqn::DqnLearner>(c, dqn::build_encoder(c, small_station(), kFootprint), seed);
}

// What each reader of a railsan state file does with the file; only CheckpointError (and the
// std::invalid_argument of Episode::restore, which the server turns into its own error) may come out.
inline void read_state_files(const fs::path& file) {
  static const auto learner = make_learner();
  static const sim::SimConfig config = state_config();
  try {
    (void)checkpoint::inspect(file);  // railsan team
  } catch (const checkpoint::CheckpointError&) {
  }
  try {
    (void)checkpoint::load(file, *learner, kFootprint);  // railsan-agent --team
  } catch (const checkpoint::CheckpointError&) {
  }
  try {
    dqn::ReplayBuffer replay(learner_config().replay_capacity);
    checkpoint::load_replay(file, replay, small_station()->rows(), small_station()->cols());
  } catch (const checkpoint::CheckpointError&) {
  }
  try {
    const checkpoint::ServerState s = checkpoint::load_server_state(file, *small_station());  // railsan-server --resume
    if (s.in_episode) (void)sim::Episode::restore(small_station(), config, s.episode);
  } catch (const checkpoint::CheckpointError&) {
  } catch (const std::invalid_argument&) {
  }
}

}  // namespace railsan::fuzz
