#include "nn/network.h"

#include <iterator>

#include <cmath>
#include <stdexcept>

namespace railsan::nn {

Network& Network::conv(int out_channels, int kernel, int stride, int padding, base::Rng& rng) {
  layers_.push_back(std::make_unique<Conv2d>(output_shape(), out_channels, kernel, stride, padding, rng));
  return *this;
}
Network& Network::relu() {
  layers_.push_back(std::make_unique<ReLU>(output_shape()));
  return *this;
}
Network& Network::flatten() {
  layers_.push_back(std::make_unique<Flatten>(output_shape()));
  return *this;
}
Network& Network::linear(int out, base::Rng& rng) {
  layers_.push_back(std::make_unique<Linear>(output_shape().size(), out, rng));
  return *this;
}

Network& Network::dueling(int hidden, int actions, base::Rng& rng) {
  layers_.push_back(std::make_unique<DuelingHead>(output_shape().size(), hidden, actions, rng));
  return *this;
}

Matrix Network::forward(const Matrix& x) {
  inputs_.resize(layers_.size() + 1);
  inputs_[0] = x;
  return run_layers();
}

Matrix Network::forward(Matrix&& x) {
  inputs_.resize(layers_.size() + 1);
  inputs_[0] = std::move(x);
  return run_layers();
}

Matrix Network::run_layers() {
  for (std::size_t i = 0; i < layers_.size(); ++i) inputs_[i + 1] = layers_[i]->forward(inputs_[i]);
  return inputs_.back();
}

void Network::backward(const Matrix& dloss) {
  Matrix g = dloss;
  if (layers_.empty()) return;
  for (auto it = layers_.rbegin(); std::next(it) != layers_.rend(); ++it) g = (*it)->backward(g);
  layers_.front()->backward_params(g);  // nobody needs the gradient of the input
}

void Network::zero_grad() {
  for (Param* p : params()) {
    p->grad.setZero();
    p->stale = false;
  }
}

std::vector<Param*> Network::params() {
  std::vector<Param*> all;
  for (auto& layer : layers_)
    for (Param* p : layer->params()) all.push_back(p);
  return all;
}

std::size_t Network::parameter_count() {
  std::size_t n = 0;
  for (Param* p : params()) n += static_cast<std::size_t>(p->value.size());
  return n;
}

std::string Network::describe() const {
  std::string s;
  for (const auto& layer : layers_) s += (s.empty() ? "" : " | ") + layer->describe();
  return s;
}

void Network::copy_parameters_from(Network& other) {
  auto mine = params(), theirs = other.params();
  if (mine.size() != theirs.size()) throw std::invalid_argument("copy_parameters_from: different architectures");
  for (std::size_t i = 0; i < mine.size(); ++i) {
    if (mine[i]->value.rows() != theirs[i]->value.rows() || mine[i]->value.cols() != theirs[i]->value.cols()) {
      throw std::invalid_argument("copy_parameters_from: different architectures");
    }
    mine[i]->value = theirs[i]->value;
    ++mine[i]->version;
  }
}

void Network::parameters_changed() {
  for (Param* p : params()) ++p->version;
}

int Network::set_half_inference(bool on, std::size_t min_weights) {
  int n = 0;
  for (auto& layer : layers_) {
    auto* linear = dynamic_cast<Linear*>(layer.get());
    if (linear != nullptr && linear->weight_count() >= min_weights && linear->set_half_inference(on) && on) ++n;
  }
  return n;
}

Loss mse(const Matrix& p, const Matrix& t) {
  const Matrix e = p - t;
  const auto n = static_cast<double>(e.size());
  return {static_cast<double>(e.squaredNorm()) / n, static_cast<float>(2.0 / n) * e};
}

Loss huber(const Matrix& p, const Matrix& t, double delta) {
  const Matrix e = p - t;
  const auto n = static_cast<double>(e.size());
  const auto d = static_cast<float>(delta);
  double value = 0.0;
  Matrix grad(e.rows(), e.cols());
  for (Eigen::Index i = 0; i < e.size(); ++i) {
    const float x = e.data()[i];
    if (std::fabs(x) <= d) {
      value += 0.5 * x * x;
      grad.data()[i] = x;
    } else {
      value += delta * (std::fabs(x) - 0.5 * delta);
      grad.data()[i] = x > 0 ? d : -d;
    }
  }
  grad /= static_cast<float>(n);
  return {value / n, grad};
}

Loss weighted_huber(const Matrix& p, const Matrix& t, const Matrix& w, double delta) {
  if (w.rows() != p.rows() || w.cols() != p.cols()) throw std::invalid_argument("weighted_huber: weights of another shape");
  Loss plain = huber(p, t, delta);
  // Both the value and the gradient are means of per-element terms: weighting each term weights both.
  const Matrix e = p - t;
  double value = 0.0;
  for (Eigen::Index i = 0; i < e.size(); ++i) {
    const double x = std::fabs(static_cast<double>(e.data()[i]));
    value += w.data()[i] * (x <= delta ? 0.5 * x * x : delta * (x - 0.5 * delta));
  }
  plain.value = value / static_cast<double>(e.size());
  plain.grad = plain.grad.cwiseProduct(w);
  return plain;
}

Adam::Adam(std::vector<Param*> params, AdamConfig config) : params_(std::move(params)), config_(config) {
  for (Param* p : params_) {
    m_.push_back(Matrix::Zero(p->value.rows(), p->value.cols()));
    v_.push_back(Matrix::Zero(p->value.rows(), p->value.cols()));
  }
}

void Adam::step() {
  ++t_;
  const double c1 = 1.0 - std::pow(config_.beta1, static_cast<double>(t_));
  const double c2 = 1.0 - std::pow(config_.beta2, static_cast<double>(t_));
  const auto b1 = static_cast<float>(config_.beta1), b2 = static_cast<float>(config_.beta2);
  const auto step_size = static_cast<float>(config_.learning_rate * std::sqrt(c2) / c1);
  const auto eps = static_cast<float>(config_.epsilon * std::sqrt(c2));
  // One pass per tensor: m, v and the weights are read and written once, the gradient read
  // (the dense layer of the paper network has 5.3 M weights, so this step is memory-bound).
  for (std::size_t i = 0; i < params_.size(); ++i) {
    Param& p = *params_[i];
    float* m = m_[i].data();
    float* v = v_[i].data();
    float* w = p.value.data();
    float* g = p.grad.data();
    const Eigen::Index n = p.value.size();
    if (p.stale) {  // no backward since the last step: a zero gradient
      for (Eigen::Index j = 0; j < n; ++j) {
        m[j] *= b1;
        v[j] *= b2;
        w[j] -= step_size * m[j] / (std::sqrt(v[j]) + eps);
      }
      ++p.version;
      continue;
    }
    for (Eigen::Index j = 0; j < n; ++j) {
      const float gj = g[j];
      const float mj = b1 * m[j] + (1.0f - b1) * gj;
      const float vj = b2 * v[j] + (1.0f - b2) * gj * gj;
      m[j] = mj;
      v[j] = vj;
      w[j] -= step_size * mj / (std::sqrt(vj) + eps);
    }
    p.stale = true;
    ++p.version;
  }
}

}  // namespace railsan::nn
