#include "dqn/learner.h"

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
  return c;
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
    return r;
  }();
  return registry;
}

DqnConfig preset(const std::string& name) { return presets().at(name); }

std::vector<std::string> preset_names() { return presets().names(); }

nn::Network build_network(const DqnConfig& config, nn::Shape input, base::Rng& rng) {
  nn::Network net(input);
  if (config.preset == "paper") {
    net.conv(32, 8, 4, 0, rng).relu().conv(64, 4, 2, 0, rng).relu().conv(64, 3, 1, 0, rng).relu().flatten();
    net.linear(512, rng).relu().linear(8, rng);
  } else if (config.preset == "fast") {
    // 21 x 21 window: 16 x 21 x 21, 32 x 10 x 10, 32 x 4 x 4, then 128 and 8.
    net.conv(16, 3, 1, 1, rng).relu().conv(32, 3, 2, 0, rng).relu().conv(32, 3, 2, 0, rng).relu().flatten();
    net.linear(128, rng).relu().linear(8, rng);
  } else {
    net.conv(16, 3, 1, 1, rng).relu().conv(32, 3, 2, 0, rng).relu().flatten().linear(128, rng).relu().linear(8, rng);
  }
  return net;
}

std::unique_ptr<Encoder> build_encoder(const DqnConfig& config, std::shared_ptr<const sim::StationMap> map,
                                       int footprint_radius_cells) {
  if (config.encoder == "full") return std::make_unique<FullStateEncoder>(map, footprint_radius_cells);
  if (config.encoder == "egocentric") {
    return std::make_unique<EgocentricEncoder>(map, config.window_half, config.window_scale);
  }
  throw std::invalid_argument("unknown encoder '" + config.encoder + "' (available: full, egocentric)");
}

std::vector<float> td_targets(const nn::Matrix& q_next_target, const nn::Matrix& q_next_main,
                              const std::vector<float>& rewards, const std::vector<bool>& done, double gamma,
                              bool double_dqn) {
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
    const double bootstrap = done[i] ? 0.0 : gamma * q_next_target(row, best);
    y[i] = static_cast<float>(rewards[i] + bootstrap);
  }
  return y;
}

namespace {
// Main and target networks start from the same weights: the same stream of the learner's seed.
nn::Network initial_network(const DqnConfig& config, nn::Shape input, std::uint64_t seed) {
  base::Rng init(base::derive_seed(seed, 1));
  return build_network(config, input, init);
}
}  // namespace

DqnLearner::DqnLearner(DqnConfig config, std::unique_ptr<Encoder> encoder, std::uint64_t seed)
    : config_(std::move(config)),
      encoder_(std::move(encoder)),
      rng_(seed),
      main_(initial_network(config_, encoder_->shape(), seed)),
      target_(initial_network(config_, encoder_->shape(), seed)),
      adam_(main_.params(), nn::AdamConfig{config_.learning_rate}),
      replay_(config_.replay_capacity) {}

nn::Matrix DqnLearner::encode_batch(const std::vector<const RawObservation*>& obs) const {
  nn::Matrix x(static_cast<Eigen::Index>(obs.size()), encoder_->shape().size());
  for (std::size_t i = 0; i < obs.size(); ++i) encoder_->encode(*obs[i], x.row(static_cast<Eigen::Index>(i)).data());
  return x;
}

int DqnLearner::act(const RawObservation& obs, bool explore) {
  if (explore && rng_.uniform01() < epsilon()) return static_cast<int>(rng_.below(8));
  const nn::Matrix q = main_.forward(encode_batch({&obs}));
  Eigen::Index best = 0;
  q.row(0).maxCoeff(&best);
  return static_cast<int>(best);
}

bool DqnLearner::observe(Transition t) {
  replay_.add(std::move(t));
  ++env_steps_;
  if (env_steps_ < config_.learn_start || env_steps_ % config_.train_every != 0) return false;
  train_step();
  return true;
}

double DqnLearner::train_step() {
  const auto batch = replay_.sample(static_cast<std::size_t>(config_.batch_size), rng_);
  std::vector<const RawObservation*> states, nexts;
  std::vector<float> rewards;
  std::vector<bool> done;
  for (const Transition* t : batch) {
    states.push_back(&t->state);
    nexts.push_back(&t->next);
    rewards.push_back(t->reward);
    done.push_back(t->done);
  }
  const nn::Matrix next_x = encode_batch(nexts);
  const nn::Matrix q_next_target = target_.forward(next_x);
  const nn::Matrix q_next_main = config_.double_dqn ? main_.forward(next_x) : q_next_target;
  const std::vector<float> y = td_targets(q_next_target, q_next_main, rewards, done, config_.gamma, config_.double_dqn);

  const nn::Matrix q = main_.forward(encode_batch(states));
  // The loss is the Huber loss of Q(s, a) for the action taken, averaged over the batch; its
  // gradient flows back through that column only.
  const auto n = static_cast<Eigen::Index>(batch.size());
  nn::Matrix q_taken(n, 1), y_taken(n, 1);
  for (Eigen::Index i = 0; i < n; ++i) {
    q_taken(i, 0) = q(i, batch[static_cast<std::size_t>(i)]->action);
    y_taken(i, 0) = y[static_cast<std::size_t>(i)];
  }
  const nn::Loss loss = nn::huber(q_taken, y_taken, config_.huber_delta);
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
