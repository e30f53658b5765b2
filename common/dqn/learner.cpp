#include "dqn/learner.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace railsan::dqn {

DqnConfig paper_preset() {
  DqnConfig c;
  c.preset = "paper";
  c.replay_capacity = 10'000;
  c.batch_size = 32;
  c.gamma = 0.99;
  c.learning_rate = 2.5e-4;
  c.train_every = 4;
  c.target_sync_every = 10'000 / 4;  // the paper's 10^4 counts environment steps: 2500 training steps
  c.learn_start = 1'000;
  c.epsilon = {1.0, 0.1, 100'000};
  c.encoder = "full";
  c.network = "paper";
  return c;
}

DqnConfig fast_preset() {
  DqnConfig c;
  c.preset = "fast";
  c.version = 2;  // 2: a third convolution, so the dense layer is 512 x 128 (81k parameters)
  c.replay_capacity = 20'000;
  c.batch_size = 32;
  c.gamma = 0.95;
  c.learning_rate = 1e-3;
  c.train_every = 4;
  c.target_sync_every = 250;
  c.learn_start = 500;
  c.epsilon = {1.0, 0.05, 20'000};
  c.double_dqn = true;
  c.encoder = "egocentric";
  c.window_half = 10;
  c.window_scale = 4;
  c.network = "fast";
  return c;
}

DqnConfig small_preset() {
  DqnConfig c = fast_preset();
  c.preset = "small";
  c.version = 1;
  c.replay_capacity = 10'000;
  c.gamma = 0.9;
  c.target_sync_every = 100;
  c.learn_start = 200;
  c.epsilon = {1.0, 0.05, 4'000};
  c.window_half = 5;
  c.window_scale = 2;
  c.network = "small";
  return c;
}

// The ablation's variants: fast with one option each, and with all three. The values are the
// papers' usual ones, scaled to fast's budget: 3 steps (Hessel et al. 2018 found 3 best on Atari),
// alpha 0.6 and beta from 0.4 (Schaul et al.), beta reaching 1 after 25 000 training steps (about
// 100 000 transitions per robot, roughly the length of the shipped teams' training).
DqnConfig fast_nstep_preset() {
  DqnConfig c = fast_preset();
  c.preset = "fast-nstep";
  c.version = 1;
  c.n_step = 3;
  return c;
}

DqnConfig fast_per_preset() {
  DqnConfig c = fast_preset();
  c.preset = "fast-per";
  c.version = 1;
  c.per_alpha = 0.6;
  c.per_beta_start = 0.4;
  c.per_beta_steps = 25'000;
  c.per_epsilon = 1e-3;
  return c;
}

DqnConfig fast_dueling_preset() {
  DqnConfig c = fast_preset();
  c.preset = "fast-dueling";
  c.version = 1;
  c.dueling = true;
  return c;
}

DqnConfig fast_plus_preset() {
  DqnConfig c = fast_per_preset();
  c.preset = "fast-plus";
  c.n_step = 3;
  c.dueling = true;
  return c;
}

// `fast` with the dirt channels: which cells are still dirty by the clean fraction's test, at the
// default cleaning.clean_threshold (0.05), beside the priorities.
DqnConfig fast_dirt_preset() {
  DqnConfig c = fast_preset();
  c.preset = "fast-dirt";
  c.version = 1;
  c.dirt_threshold = 0.05;
  return c;
}

// `fast` with the teammate channels: where the other robots stand, at both scales.
DqnConfig fast_mates_preset() {
  DqnConfig c = fast_preset();
  c.preset = "fast-mates";
  c.version = 1;
  c.teammates = true;
  return c;
}

// `fast` with the count bonus: 0.05 for each cell made clean, so that a footprint of nine dirty
// cells (radius 1) adds 0.45, about what one step of Eq. (2) pays in the tail of an episode.
DqnConfig fast_count_preset() {
  DqnConfig c = fast_preset();
  c.preset = "fast-count";
  c.version = 1;
  c.clean_bonus = 0.05;
  return c;
}

// `fast` with a coarser second view: blocks of 8 instead of 4, so the window shows 84 cells each
// way (all of Termini from anywhere on it) at half the detail beyond the near view.
DqnConfig fast_wide_preset() {
  DqnConfig c = fast_preset();
  c.preset = "fast-wide";
  c.version = 1;
  c.window_scale = 8;
  return c;
}

// `fast` with the global view (issue 29): the whole station pooled to the window's 21 x 21 grid,
// beside the two-scale window, so that a robot sees far dirt on any station size.
DqnConfig fast_global_preset() {
  DqnConfig c = fast_preset();
  c.preset = "fast-global";
  c.version = 1;
  c.global_view = "mean";
  return c;
}

// The same with each band's maximum: one bright cell in a band shows as bright.
DqnConfig fast_global_max_preset() {
  DqnConfig c = fast_global_preset();
  c.preset = "fast-global-max";
  c.global_view = "max";
  return c;
}

// fast-global with the teammate channels: the others at both scales and on the grid.
DqnConfig fast_global_mates_preset() {
  DqnConfig c = fast_global_preset();
  c.preset = "fast-global-mates";
  c.teammates = true;
  return c;
}

double DqnConfig::per_beta(long train_steps) const {
  if (per_beta_steps <= 0 || train_steps >= per_beta_steps) return 1.0;
  return per_beta_start + (1.0 - per_beta_start) * static_cast<double>(std::max(0L, train_steps)) /
                              static_cast<double>(per_beta_steps);
}

void PresetRegistry::add(std::string name, DqnConfig (*make)()) {
  for (const auto& p : presets_) {
    if (p.first == name) throw std::logic_error("DQN preset '" + name + "' is registered twice");
  }
  presets_.emplace_back(std::move(name), make);
}

DqnConfig PresetRegistry::at(std::string_view name) const {
  for (const auto& p : presets_) {
    if (p.first == name) return p.second();
  }
  std::string available;
  for (const auto& p : presets_) available += (available.empty() ? "" : ", ") + p.first;
  throw std::invalid_argument("unknown DQN preset '" + std::string(name) + "' (available: " + available + ")");
}

std::vector<std::string> PresetRegistry::names() const {
  std::vector<std::string> names;
  for (const auto& p : presets_) names.push_back(p.first);
  return names;
}

const PresetRegistry& presets() {
  static const PresetRegistry registry = [] {
    PresetRegistry r;
    r.add("fast", fast_preset);
    r.add("paper", paper_preset);
    r.add("small", small_preset);
    r.add("fast-nstep", fast_nstep_preset);
    r.add("fast-per", fast_per_preset);
    r.add("fast-dueling", fast_dueling_preset);
    r.add("fast-plus", fast_plus_preset);
    r.add("fast-wide", fast_wide_preset);
    r.add("fast-dirt", fast_dirt_preset);
    r.add("fast-mates", fast_mates_preset);
    r.add("fast-count", fast_count_preset);
    r.add("fast-global", fast_global_preset);
    r.add("fast-global-max", fast_global_max_preset);
    r.add("fast-global-mates", fast_global_mates_preset);
    return r;
  }();
  return registry;
}

DqnConfig preset(const std::string& name) { return presets().at(name); }

std::vector<std::string> preset_names() { return presets().names(); }

nn::Network build_network(const DqnConfig& config, nn::Shape input, base::Rng& rng) {
  nn::Network net(input);
  int hidden = 128;
  if (config.network == "paper") {
    net.conv(32, 8, 4, 0, rng).relu().conv(64, 4, 2, 0, rng).relu().conv(64, 3, 1, 0, rng).relu().flatten();
    hidden = 512;
  } else if (config.network == "fast") {
    // 21 x 21 window: 16 x 21 x 21, 32 x 10 x 10, 32 x 4 x 4, then 128 and 8.
    net.conv(16, 3, 1, 1, rng).relu().conv(32, 3, 2, 0, rng).relu().conv(32, 3, 2, 0, rng).relu().flatten();
  } else if (config.network == "small") {
    net.conv(16, 3, 1, 1, rng).relu().conv(32, 3, 2, 0, rng).relu().flatten();
  } else {
    throw std::invalid_argument("unknown network '" + config.network + "' (available: paper, fast, small)");
  }
  if (config.dueling) {
    net.dueling(hidden, 8, rng);
  } else {
    net.linear(hidden, rng).relu().linear(8, rng);
  }
  return net;
}

std::unique_ptr<Encoder> build_encoder(const DqnConfig& config, std::shared_ptr<const sim::StationMap> map,
                                       int footprint_radius_cells) {
  if (config.encoder == "full") return std::make_unique<FullStateEncoder>(map, footprint_radius_cells);
  if (config.encoder == "egocentric") {
    return std::make_unique<EgocentricEncoder>(map, config.window_half, config.window_scale, config.dirt_threshold,
                                               config.teammates, global_view_of(config.global_view));
  }
  throw std::invalid_argument("unknown encoder '" + config.encoder + "' (available: full, egocentric)");
}

std::vector<float> td_targets(const nn::Matrix& q_next_target, const nn::Matrix& q_next_main,
                              const std::vector<float>& rewards, const std::vector<bool>& done, double gamma,
                              bool double_dqn) {
  return td_targets(q_next_target, q_next_main, rewards, done,
                    std::vector<double>(static_cast<std::size_t>(q_next_target.rows()), gamma), double_dqn);
}

std::vector<float> td_targets(const nn::Matrix& q_next_target, const nn::Matrix& q_next_main,
                              const std::vector<float>& rewards, const std::vector<bool>& done,
                              const std::vector<double>& discounts, bool double_dqn) {
  const auto n = static_cast<std::size_t>(q_next_target.rows());
  std::vector<float> y(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto row = static_cast<Eigen::Index>(i);
    Eigen::Index best = 0;
    if (double_dqn) {
      q_next_main.row(row).maxCoeff(&best);
    } else {
      q_next_target.row(row).maxCoeff(&best);
    }
    const double bootstrap = done[i] ? 0.0 : discounts[i] * q_next_target(row, best);
    y[i] = static_cast<float>(rewards[i] + bootstrap);
  }
  return y;
}

NStepAccumulator::NStepAccumulator(int n, double gamma) : n_(n), gamma_(gamma) {
  if (n < 1) throw std::invalid_argument(fmt::format("n_step is {}; it must be >= 1", n));
}

Transition NStepAccumulator::fold(std::size_t first, bool done) const {
  Transition t = pending_[first];
  double ret = 0.0, discount = 1.0;
  for (std::size_t k = first; k < pending_.size(); ++k) {
    ret += discount * static_cast<double>(pending_[k].reward);
    discount *= gamma_;
  }
  t.reward = static_cast<float>(ret);
  t.next = pending_.back().next;
  t.done = done;
  t.horizon = static_cast<int>(pending_.size() - first);
  return t;
}

std::vector<Transition> NStepAccumulator::push(Transition step) {
  if (n_ == 1) return {std::move(step)};  // one-step DQN: the transition as it came
  const bool done = step.done;
  pending_.push_back(std::move(step));
  std::vector<Transition> out;
  if (done) {
    for (std::size_t first = 0; first < pending_.size(); ++first) out.push_back(fold(first, true));
    pending_.clear();
  } else if (pending_.size() == static_cast<std::size_t>(n_)) {
    out.push_back(fold(0, false));
    pending_.erase(pending_.begin());
  }
  return out;
}

namespace {
// Main and target networks start from the same weights: the same stream of the learner's seed.
nn::Network initial_network(const DqnConfig& config, nn::Shape input, std::uint64_t seed) {
  base::Rng init(base::derive_seed(seed, 1));
  return build_network(config, input, init);
}

// The options' ranges, checked before anything is built (a bad preset names its field).
const DqnConfig& checked(const DqnConfig& c) {
  auto refuse = [&](const std::string& what) {
    throw std::invalid_argument(fmt::format("DQN preset '{}': {}", c.preset, what));
  };
  if (c.n_step < 1) refuse(fmt::format("n_step is {}; it must be >= 1", c.n_step));
  if (!(c.per_alpha >= 0.0 && c.per_alpha <= 1.0)) refuse(fmt::format("per_alpha is {}; it must be in [0, 1]", c.per_alpha));
  if (!(c.per_beta_start >= 0.0 && c.per_beta_start <= 1.0)) {
    refuse(fmt::format("per_beta_start is {}; it must be in [0, 1]", c.per_beta_start));
  }
  if (c.per_beta_steps < 0) refuse(fmt::format("per_beta_steps is {}; it must be >= 0", c.per_beta_steps));
  if (!(c.per_epsilon > 0.0) || !std::isfinite(c.per_epsilon)) {
    refuse(fmt::format("per_epsilon is {}; it must be > 0", c.per_epsilon));
  }
  if (!(c.dirt_threshold >= 0.0 && c.dirt_threshold < 1.0)) {
    refuse(fmt::format("dirt_threshold is {}; it must be in [0, 1)", c.dirt_threshold));
  }
  if (c.dirt_threshold > 0.0 && c.encoder != "egocentric") {
    refuse(fmt::format("dirt_threshold is {} but the encoder is '{}'; dirt channels are the egocentric encoder's",
                       c.dirt_threshold, c.encoder));
  }
  if (!(c.clean_bonus >= 0.0) || !std::isfinite(c.clean_bonus)) {
    refuse(fmt::format("clean_bonus is {}; it must be >= 0 and finite", c.clean_bonus));
  }
  if (!(c.clean_bonus_threshold >= 0.0 && c.clean_bonus_threshold < 1.0)) {
    refuse(fmt::format("clean_bonus_threshold is {}; it must be in [0, 1)", c.clean_bonus_threshold));
  }
  if (c.teammates && c.encoder != "egocentric") {
    refuse(fmt::format("teammates is on but the encoder is '{}'; teammate channels are the egocentric encoder's", c.encoder));
  }
  if (!c.global_view.empty() && c.global_view != "mean" && c.global_view != "max") {
    refuse(fmt::format("global_view is '{}'; it must be empty, mean or max", c.global_view));
  }
  if (!c.global_view.empty() && c.encoder != "egocentric") {
    refuse(fmt::format("global_view is '{}' but the encoder is '{}'; the global view is the egocentric encoder's",
                       c.global_view, c.encoder));
  }
  return c;
}
}  // namespace

DqnLearner::DqnLearner(DqnConfig config, std::unique_ptr<Encoder> encoder, std::uint64_t seed)
    : config_(checked(config)),
      encoder_(std::move(encoder)),
      rng_(seed),
      main_(initial_network(config_, encoder_->shape(), seed)),
      target_(initial_network(config_, encoder_->shape(), seed)),
      adam_(main_.params(), nn::AdamConfig{config_.learning_rate}),
      replay_(config_.replay_capacity, config_.per_alpha),
      n_step_(config_.n_step, config_.gamma) {}

nn::Matrix DqnLearner::encode_batch(const std::vector<const RawObservation*>& obs) const {
  nn::Matrix x(static_cast<Eigen::Index>(obs.size()), encoder_->shape().size());
  for (std::size_t i = 0; i < obs.size(); ++i) encoder_->encode(*obs[i], x.row(static_cast<Eigen::Index>(i)).data());
  return x;
}

int DqnLearner::act(const RawObservation& obs, bool explore, const std::array<bool, 8>* allowed) {
  if (explore && rng_.uniform01() < epsilon()) return static_cast<int>(rng_.below(8));
  const nn::Matrix q = main_.forward(encode_batch({&obs}));
  Eigen::Index best = 0;
  q.row(0).maxCoeff(&best);
  if (allowed != nullptr && !(*allowed)[static_cast<std::size_t>(best)]) {
    int masked = -1;  // the first of the allowed actions with the largest value, as maxCoeff picks
    for (int a = 0; a < static_cast<int>(q.cols()) && a < 8; ++a) {
      if ((*allowed)[static_cast<std::size_t>(a)] && (masked < 0 || q(0, a) > q(0, masked))) masked = a;
    }
    if (masked >= 0) best = masked;
  }
  return static_cast<int>(best);
}

bool DqnLearner::observe(Transition t) {
  for (Transition& ready : n_step_.push(std::move(t))) replay_.add(std::move(ready));
  ++env_steps_;
  if (env_steps_ < config_.learn_start || env_steps_ % config_.train_every != 0) return false;
  if (replay_.size() == 0) return false;  // n-step: the first n - 1 steps store nothing yet
  train_step();
  return true;
}

double DqnLearner::train_step() {
  const auto size = static_cast<std::size_t>(config_.batch_size);
  std::vector<const Transition*> batch;
  PrioritizedBatch drawn;
  if (replay_.prioritized()) {
    drawn = replay_.sample_prioritized(size, config_.per_beta(train_steps_), rng_);
    for (std::size_t s : drawn.slots) batch.push_back(&replay_.slot(s));
  } else {
    batch = replay_.sample(size, rng_);
  }
  std::vector<const RawObservation*> states, nexts;
  std::vector<float> rewards;
  std::vector<bool> done;
  std::vector<double> discounts;
  for (const Transition* t : batch) {
    states.push_back(&t->state);
    nexts.push_back(&t->next);
    rewards.push_back(t->reward);
    done.push_back(t->done);
    discounts.push_back(t->horizon == 1 ? config_.gamma : std::pow(config_.gamma, t->horizon));
  }
  const nn::Matrix next_x = encode_batch(nexts);
  const nn::Matrix q_next_target = target_.forward(next_x);
  const nn::Matrix q_next_main = config_.double_dqn ? main_.forward(next_x) : q_next_target;
  const std::vector<float> y = td_targets(q_next_target, q_next_main, rewards, done, discounts, config_.double_dqn);

  const nn::Matrix q = main_.forward(encode_batch(states));
  // The loss is the Huber loss of Q(s, a) for the action taken, averaged over the batch; its
  // gradient flows back through that column only.
  const auto n = static_cast<Eigen::Index>(batch.size());
  nn::Matrix q_taken(n, 1), y_taken(n, 1);
  for (Eigen::Index i = 0; i < n; ++i) {
    q_taken(i, 0) = q(i, batch[static_cast<std::size_t>(i)]->action);
    y_taken(i, 0) = y[static_cast<std::size_t>(i)];
  }
  nn::Loss loss;
  if (replay_.prioritized()) {
    // Each sample's update is scaled by its importance weight, and its priority becomes its new
    // |TD error| + epsilon (Schaul et al. 2016, Algorithm 1).
    nn::Matrix w(n, 1);
    for (Eigen::Index i = 0; i < n; ++i) w(i, 0) = static_cast<float>(drawn.weights[static_cast<std::size_t>(i)]);
    loss = nn::weighted_huber(q_taken, y_taken, w, config_.huber_delta);
    for (Eigen::Index i = 0; i < n; ++i) {
      const double delta = std::fabs(static_cast<double>(y_taken(i, 0)) - static_cast<double>(q_taken(i, 0)));
      replay_.set_priority(drawn.slots[static_cast<std::size_t>(i)], delta + config_.per_epsilon);
    }
  } else {
    loss = nn::huber(q_taken, y_taken, config_.huber_delta);
  }
  nn::Matrix grad = nn::Matrix::Zero(q.rows(), q.cols());
  for (Eigen::Index i = 0; i < n; ++i) grad(i, batch[static_cast<std::size_t>(i)]->action) = loss.grad(i, 0);
  main_.backward(grad);
  adam_.step();
  ++train_steps_;
  if (train_steps_ % config_.target_sync_every == 0) target_.copy_parameters_from(main_);
  last_loss_ = loss.value;
  last_mean_q_ = static_cast<double>(q.mean());
  return last_loss_;
}

namespace {

std::vector<nn::Matrix> values_of(nn::Network& net) {
  std::vector<nn::Matrix> v;
  for (nn::Param* p : net.params()) v.push_back(p->value);
  return v;
}

// A restored tensor list must be this learner's: as many tensors, each of the same shape.
void require_shapes(const char* part, const std::vector<nn::Matrix>& got, const std::vector<nn::Matrix>& want) {
  if (got.size() != want.size()) {
    throw std::invalid_argument(fmt::format("{} holds {} tensors, the learner has {}", part, got.size(), want.size()));
  }
  for (std::size_t i = 0; i < want.size(); ++i) {
    if (got[i].rows() != want[i].rows() || got[i].cols() != want[i].cols()) {
      throw std::invalid_argument(fmt::format("{} tensor {} is {} x {}, the learner's is {} x {}", part, i,
                                              got[i].rows(), got[i].cols(), want[i].rows(), want[i].cols()));
    }
  }
}

void assign(nn::Network& net, std::vector<nn::Matrix>& values) {
  auto params = net.params();
  for (std::size_t i = 0; i < params.size(); ++i) params[i]->value = std::move(values[i]);
  net.parameters_changed();
}

}  // namespace

DqnLearner::State DqnLearner::snapshot(bool full) {
  State s;
  s.main = values_of(main_);
  if (full) {
    s.target = values_of(target_);
    s.adam_m = adam_.first_moments();
    s.adam_v = adam_.second_moments();
    s.adam_steps = adam_.steps();
    s.rng = rng_.state();
  }
  s.env_steps = env_steps_;
  s.train_steps = train_steps_;
  s.last_loss = last_loss_;
  s.last_mean_q = last_mean_q_;
  return s;
}

void DqnLearner::restore(State s) {
  const std::vector<nn::Matrix> shapes = values_of(main_);
  require_shapes("main", s.main, shapes);
  const bool full = !s.target.empty();
  if (full) {
    require_shapes("target", s.target, shapes);
    require_shapes("adam_m", s.adam_m, shapes);
    require_shapes("adam_v", s.adam_v, shapes);
    if ((s.rng[0] | s.rng[1] | s.rng[2] | s.rng[3]) == 0) throw std::invalid_argument("the random state is all zero");
    if (s.adam_steps < 0) throw std::invalid_argument("negative optimiser step count");
  } else if (!s.adam_m.empty() || !s.adam_v.empty()) {
    throw std::invalid_argument("optimiser state without a target network");
  }
  if (s.env_steps < 0 || s.train_steps < 0) throw std::invalid_argument("negative step counters");

  // Everything checked: only now does the learner change.
  assign(main_, s.main);
  if (full) {
    assign(target_, s.target);
    adam_.first_moments() = std::move(s.adam_m);
    adam_.second_moments() = std::move(s.adam_v);
    adam_.set_steps(s.adam_steps);
    rng_.set_state(s.rng);
  } else {
    target_.copy_parameters_from(main_);
    for (auto& x : adam_.first_moments()) x.setZero();
    for (auto& x : adam_.second_moments()) x.setZero();
    adam_.set_steps(0);
  }
  env_steps_ = s.env_steps;
  train_steps_ = s.train_steps;
  last_loss_ = s.last_loss;
  last_mean_q_ = s.last_mean_q;
}

}  // namespace railsan::dqn
