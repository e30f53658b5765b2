#pragma once
// A sequential network, the two DQN losses and the Adam optimiser.
#include <memory>
#include <string>
#include <vector>

#include "nn/layers.h"

namespace railsan::nn {

class Network {
 public:
  explicit Network(Shape input) : input_(input) {}
  // Layers are added in order; each takes the previous output's shape.
  Network& conv(int out_channels, int kernel, int stride, int padding, base::Rng& rng);
  Network& relu();
  Network& flatten();
  Network& linear(int out, base::Rng& rng);
  Network& dueling(int hidden, int actions, base::Rng& rng);  // DuelingHead on the flat features

  // Keeps every layer's input until the next forward (for backward); an rvalue input is moved in.
  Matrix forward(const Matrix& x);
  Matrix forward(Matrix&& x);
  // Back-propagates the loss gradient of the last forward; parameter gradients accumulate.
  void backward(const Matrix& dloss);
  void zero_grad();
  std::vector<Param*> params();
  std::size_t parameter_count();
  Shape input_shape() const { return input_; }
  Shape output_shape() const { return layers_.empty() ? input_ : layers_.back()->output_shape(); }
  std::string describe() const;
  // Copies every parameter value from a network of the same architecture (the target network sync).
  void copy_parameters_from(Network& other);
  // Counts a write to every parameter (after setting values by hand, e.g. a checkpoint load).
  void parameters_changed();
  // Single states through the dense layers of at least `min_weights` weights in half precision
  // (Linear::set_half_inference): for acting without learning. Returns how many layers use it.
  int set_half_inference(bool on, std::size_t min_weights = std::size_t{1} << 20);

 private:
  Matrix run_layers();
  Shape input_;
  std::vector<std::unique_ptr<Layer>> layers_;
  std::vector<Matrix> inputs_;  // inputs_[i]: layer i's input in the last forward
};

struct Loss {
  double value = 0.0;  // mean over the elements
  Matrix grad;         // d value / d prediction
};

// Mean squared error: mean((p - t)^2).
Loss mse(const Matrix& prediction, const Matrix& target);
// Huber loss with threshold delta: 0.5 e^2 for |e| <= delta, delta (|e| - 0.5 delta) beyond; mean.
Loss huber(const Matrix& prediction, const Matrix& target, double delta = 1.0);
// The same with a weight per element (prioritized replay's importance weights): mean(w * huber).
Loss weighted_huber(const Matrix& prediction, const Matrix& target, const Matrix& weights, double delta = 1.0);

struct AdamConfig {
  double learning_rate = 2.5e-4;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double epsilon = 1e-8;
};

class Adam {
 public:
  Adam(std::vector<Param*> params, AdamConfig config);
  // One update from the accumulated gradients (which it then marks stale: zero).
  void step();
  long steps() const { return t_; }
  std::vector<Matrix>& first_moments() { return m_; }
  std::vector<Matrix>& second_moments() { return v_; }
  void set_steps(long t) { t_ = t; }

 private:
  std::vector<Param*> params_;
  AdamConfig config_;
  std::vector<Matrix> m_, v_;
  long t_ = 0;
};

}  // namespace railsan::nn
