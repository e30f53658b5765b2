#pragma once
// One robot's Deep Q-learner: main and target networks, its own replay buffer, epsilon-greedy
// actions on a schedule, a training step every `train_every` transitions, a target sync every
// `target_sync_every` training steps, discount gamma, optionally Double DQN.
#include <array>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "dqn/encoder.h"
#include "dqn/replay.h"
#include "nn/network.h"
#include "base/rng.h"

namespace railsan::dqn {

// A named, versioned hyperparameter set (the presets below).
struct DqnConfig {
  std::string preset = "fast";
  int version = 1;
  std::size_t replay_capacity = 10'000;
  int batch_size = 32;
  double gamma = 0.99;
  double learning_rate = 2.5e-4;
  int train_every = 4;          // transitions between training steps
  int target_sync_every = 2'500;  // training steps between two target syncs
  int learn_start = 1'000;      // transitions collected before the first training step
  EpsilonSchedule epsilon;
  bool double_dqn = false;
  double huber_delta = 1.0;
  // State encoding: "full" (the paper's 2 x m x n) or "egocentric" (two-scale window).
  std::string encoder = "full";
  int window_half = 10;
  int window_scale = 4;
  // The network family build_network makes: "paper", "fast" or "small" (the preset it came from;
  // the checkpoint records the network through its description).
  std::string network = "fast";

  // Options of the stronger learners, each off by default (docs/learning.md, "Design").
  // n-step returns: transitions of n steps, r_t + gamma r_{t+1} + ... + gamma^(n-1) r_{t+n-1},
  // bootstrapped from s_{t+n} by gamma^n; shorter at an episode's end. 1: one-step DQN.
  int n_step = 1;
  // Prioritized replay (Schaul et al. 2016), proportional: per_alpha > 0 turns it on; slots drawn
  // with probability p^alpha / sum p^alpha, p = |TD error| + per_epsilon; importance weights with
  // beta rising linearly from per_beta_start to 1 over per_beta_steps training steps.
  double per_alpha = 0.0;
  double per_beta_start = 0.4;
  long per_beta_steps = 100'000;
  double per_epsilon = 1e-3;
  // A dueling head (Wang et al. 2016) instead of the last two dense layers: value and advantage
  // streams of the same hidden width, Q = V + A - mean(A).
  bool dueling = false;
  // Dirt channels (egocentric encoder only): > 0 adds, at both scales, which cells have priority
  // above this threshold (the clean fraction's test, cleaning.clean_threshold): 6 channels, not 4.
  double dirt_threshold = 0.0;
  // Teammate channels (egocentric encoder only): where the other robots of the team stand, at both
  // scales (each teammate counts 1 in its cell, and 1 in its block of the coarse view): 2 channels
  // more. The paper's robots are anonymous to each other; with this, each still learns alone, but
  // sees whom it would chase the same dirt with.
  bool teammates = false;
  // A global view (egocentric encoder only; `fast-global`): "mean" or "max" adds the whole station
  // pooled to a grid of the window's side (its priority by band, its free share, the robot's own
  // band, and with teammates theirs): 3 or 4 channels more. "": none.
  std::string global_view;
  // A count bonus (`fast-count`): > 0 adds, to the reward the learner learns from, this much for
  // each cell of the robot's footprint after its move that was dirty before it (priority above
  // clean_bonus_threshold, the clean fraction's own test), i.e. each cell it made clean. Eq. (2)
  // pays for priority; the episode ends on a count of clean cells, and a faint dirty cell counts as
  // much there as a bright one. The run's rewards and returns stay Eq. (2)'s.
  double clean_bonus = 0.0;
  double clean_bonus_threshold = 0.05;

  double per_beta(long train_steps) const;  // the importance-sampling exponent at a training step
};

// The paper-family network and hyperparameters: conv 32 8x8/4, conv 64 4x4/2, conv 64 3x3/1,
// FC 512, 8 outputs on the full state; Adam 2.5e-4, gamma 0.99, replay 10^4, batch 32, target sync
// 10^4, train every 4.
DqnConfig paper_preset();
// Small and fast (the default): the egocentric two-scale window and a small network.
DqnConfig fast_preset();
// For small maps (tests, demos): the fast design with an 11 x 11 window and a quick schedule.
DqnConfig small_preset();
// The fast preset with one option each (for the ablation in docs/learning.md) and with all three.
DqnConfig fast_nstep_preset();
DqnConfig fast_per_preset();
DqnConfig fast_dueling_preset();
DqnConfig fast_plus_preset();
// `fast` whose coarse view averages blocks of 8 cells (84 cells each way instead of 42).
DqnConfig fast_wide_preset();
DqnConfig fast_dirt_preset();  // fast with the dirt channels (dirt_threshold 0.05)
DqnConfig fast_mates_preset();  // fast with the teammate channels
DqnConfig fast_count_preset();  // fast with the count bonus (0.05 a cell made clean)
DqnConfig fast_global_preset();        // fast with the global view, bands averaged
DqnConfig fast_global_max_preset();    // fast with the global view, each band's maximum
DqnConfig fast_global_mates_preset();  // fast-global with the teammate channels (and theirs on the grid)

// The presets by name: one registration each (learner.cpp, presets()); the CLIs' --dqn-preset
// choices and the checkpoint's preset check read it.
class PresetRegistry {
 public:
  void add(std::string name, DqnConfig (*make)());  // throws std::logic_error when the name is taken
  DqnConfig at(std::string_view name) const;       // throws std::invalid_argument naming the registered ones
  std::vector<std::string> names() const;          // in registration order

 private:
  std::vector<std::pair<std::string, DqnConfig (*)()>> presets_;
};
const PresetRegistry& presets();
DqnConfig preset(const std::string& name);  // presets().at(name)
std::vector<std::string> preset_names();    // presets().names()

// Builds the preset's network for an encoder's input shape.
nn::Network build_network(const DqnConfig& config, nn::Shape input, base::Rng& rng);
std::unique_ptr<Encoder> build_encoder(const DqnConfig& config, std::shared_ptr<const sim::StationMap> map,
                                       int footprint_radius_cells);

// The TD targets of a batch: y = r + discount * (1 - done) * Q_target(s', a*), where a* is the
// argmax of Q_target(s', .) (DQN) or of Q_main(s', .) (Double DQN), and discount is gamma^horizon
// per transition (gamma for one-step transitions).
std::vector<float> td_targets(const nn::Matrix& q_next_target, const nn::Matrix& q_next_main,
                              const std::vector<float>& rewards, const std::vector<bool>& done,
                              const std::vector<double>& discounts, bool double_dqn);
// One-step transitions: every discount is gamma.
std::vector<float> td_targets(const nn::Matrix& q_next_target, const nn::Matrix& q_next_main,
                              const std::vector<float>& rewards, const std::vector<bool>& done, double gamma,
                              bool double_dqn);

// Folds one robot's consecutive one-step transitions into n-step ones. push takes the next step
// (its s is the previous one's s') and returns what is complete: nothing until n steps are
// pending, then the n-step transition of the oldest. A done step (the goal or the timeout: the
// episode is over either way, and a one-step done transition is not bootstrapped either) flushes
// every pending one, each with the rest of the episode's rewards, done and not bootstrapped.
class NStepAccumulator {
 public:
  NStepAccumulator(int n, double gamma);  // n >= 1
  std::vector<Transition> push(Transition step);
  void clear() { pending_.clear(); }     // an episode left unfinished: its steps are dropped
  std::size_t pending() const { return pending_.size(); }

 private:
  Transition fold(std::size_t first, bool done) const;  // pending_[first..] into one transition
  int n_;
  double gamma_;
  std::vector<Transition> pending_;
};

class DqnLearner {
 public:
  DqnLearner(DqnConfig config, std::unique_ptr<Encoder> encoder, std::uint64_t seed);

  // Epsilon-greedy (explore) or greedy (evaluation) action for an observation. With `allowed`, the
  // greedy choice is the best action among the allowed ones (the exploring draw is not limited);
  // when none is allowed, the best of all.
  int act(const RawObservation& obs, bool explore, const std::array<bool, 8>* allowed = nullptr);
  // Stores a one-step transition (folded into n-step ones when n_step > 1); trains and syncs the
  // target when due. Returns true when it trained.
  bool observe(Transition t);
  // Drops the n-step steps still pending (an episode that ends without a done transition).
  void discard_pending() { n_step_.clear(); }
  // One training step on a sampled batch (public for tests); returns the loss.
  double train_step();

  double epsilon() const { return config_.epsilon.at(env_steps_); }
  long env_steps() const { return env_steps_; }
  long train_steps() const { return train_steps_; }
  double last_loss() const { return last_loss_; }
  double last_mean_q() const { return last_mean_q_; }
  const DqnConfig& config() const { return config_; }
  nn::Network& main_network() { return main_; }
  nn::Network& target_network() { return target_; }
  const ReplayBuffer& replay() const { return replay_; }
  const Encoder& encoder() const { return *encoder_; }

  // Everything the learner is beyond its config and encoder, as its owner defines it: what a
  // checkpoint saves (common/checkpoint maps it to and from its file, and never reaches further in).
  struct State {
    std::vector<nn::Matrix> main;    // the online network's parameters, in Network::params() order
    std::vector<nn::Matrix> target;  // empty: weights only (restore copies main, Adam starts afresh)
    std::vector<nn::Matrix> adam_m, adam_v;
    long adam_steps = 0;
    std::array<std::uint64_t, 4> rng{};
    long env_steps = 0, train_steps = 0;
    double last_loss = 0.0, last_mean_q = 0.0;
  };
  // full: with the target network, the optimiser and the random state (an exact resume); otherwise
  // the online weights and the counters only.
  State snapshot(bool full);
  // Throws std::invalid_argument, naming the part, when a tensor count or shape is not this
  // learner's, the random state is all zero or a counter is negative; the learner is unchanged then.
  void restore(State state);

  ReplayBuffer& replay() { return replay_; }  // the replay file (checkpoint::save_replay) fills it

 private:
  nn::Matrix encode_batch(const std::vector<const RawObservation*>& obs) const;

  DqnConfig config_;
  std::unique_ptr<Encoder> encoder_;
  base::Rng rng_;
  nn::Network main_;
  nn::Network target_;
  nn::Adam adam_;
  ReplayBuffer replay_;
  NStepAccumulator n_step_;
  long env_steps_ = 0;
  long train_steps_ = 0;
  double last_loss_ = 0.0;
  double last_mean_q_ = 0.0;
};

}  // namespace railsan::dqn
