#include "nn/layers.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace railsan::nn {

float standard_normal(sim::Rng& rng) { return static_cast<float>(rng.standard_normal()); }

namespace {
// He initialisation: N(0, 2 / fan_in), suited to ReLU networks.
Matrix he_normal(int rows, int cols, int fan_in, sim::Rng& rng) {
  Matrix m(rows, cols);
  const float sd = std::sqrt(2.0f / static_cast<float>(fan_in));
  for (int i = 0; i < m.size(); ++i) m.data()[i] = sd * standard_normal(rng);
  return m;
}
}  // namespace

Conv2d::Conv2d(Shape in, int out_channels, int kernel, int stride, int padding, sim::Rng& rng)
    : in_(in), kernel_(kernel), stride_(stride), padding_(padding) {
  if (kernel <= 0 || stride <= 0 || padding < 0 || out_channels <= 0) {
    throw std::invalid_argument("Conv2d: kernel, stride and channels must be positive, padding >= 0");
  }
  out_.channels = out_channels;
  out_.rows = (in.rows + 2 * padding - kernel) / stride + 1;
  out_.cols = (in.cols + 2 * padding - kernel) / stride + 1;
  if (out_.rows <= 0 || out_.cols <= 0) {
    throw std::invalid_argument(fmt::format("Conv2d: a {}x{} kernel does not fit a {}x{} input", kernel, kernel,
                                            in.rows, in.cols));
  }
  const int fan_in = in.channels * kernel * kernel;
  weight_ = {he_normal(out_channels, fan_in, fan_in, rng), Matrix::Zero(out_channels, fan_in), "conv.weight"};
  bias_ = {Matrix::Zero(1, out_channels), Matrix::Zero(1, out_channels), "conv.bias"};
}

std::string Conv2d::describe() const {
  return fmt::format("Conv2d({}->{}, {}x{}, stride {}, padding {}) -> {}x{}x{}", in_.channels, out_.channels, kernel_,
                     kernel_, stride_, padding_, out_.channels, out_.rows, out_.cols);
}

namespace {
// The output columns ox whose input column ox*s - p + j falls inside [0, W): [lo, hi).
struct ColumnRange {
  int lo, hi;
};
ColumnRange inside_columns(int j, int s, int p, int W, int Wo) {
  int lo = 0;
  while (lo < Wo && lo * s - p + j < 0) ++lo;
  int hi = Wo;
  while (hi > lo && (hi - 1) * s - p + j >= W) --hi;
  return {lo, hi};
}
}  // namespace

// cols(c*k*k + i*k + j, oy*Wo + ox) = image(c, oy*s - p + i, ox*s - p + j), 0 outside the image.
// The columns inside the image are found once per kernel column j, so the inner loops have no
// bounds test (with stride 1 they are plain copies).
void Conv2d::im2col(const float* image, Matrix& cols) const {
  const int k = kernel_, s = stride_, p = padding_, H = in_.rows, W = in_.cols;
  const int Ho = out_.rows, Wo = out_.cols;
  cols.resize(in_.channels * k * k, Ho * Wo);
  for (int c = 0; c < in_.channels; ++c) {
    const float* plane = image + static_cast<std::ptrdiff_t>(c) * H * W;
    for (int i = 0; i < k; ++i) {
      for (int j = 0; j < k; ++j) {
        const auto [lo, hi] = inside_columns(j, s, p, W, Wo);
        float* out = cols.row((c * k + i) * k + j).data();
        for (int oy = 0; oy < Ho; ++oy) {
          const int y = oy * s - p + i;
          float* dst = out + oy * Wo;
          if (y < 0 || y >= H) {
            std::fill(dst, dst + Wo, 0.0f);
            continue;
          }
          const float* src = plane + static_cast<std::ptrdiff_t>(y) * W;
          const int shift = j - p;  // input column of ox = ox * s + shift, >= 0 from lo on
          std::fill(dst, dst + lo, 0.0f);
          if (s == 1) {
            std::copy(src + lo + shift, src + hi + shift, dst + lo);
          } else {
            for (int ox = lo; ox < hi; ++ox) dst[ox] = src[ox * s + shift];
          }
          std::fill(dst + hi, dst + Wo, 0.0f);
        }
      }
    }
  }
}

void Conv2d::col2im(const Matrix& cols, float* image) const {
  const int k = kernel_, s = stride_, p = padding_, H = in_.rows, W = in_.cols;
  const int Ho = out_.rows, Wo = out_.cols;
  std::fill(image, image + in_.size(), 0.0f);
  for (int c = 0; c < in_.channels; ++c) {
    float* plane = image + static_cast<std::ptrdiff_t>(c) * H * W;
    for (int i = 0; i < k; ++i) {
      for (int j = 0; j < k; ++j) {
        const auto [lo, hi] = inside_columns(j, s, p, W, Wo);
        const float* src = cols.row((c * k + i) * k + j).data();
        for (int oy = 0; oy < Ho; ++oy) {
          const int y = oy * s - p + i;
          if (y < 0 || y >= H) continue;
          float* dst = plane + static_cast<std::ptrdiff_t>(y) * W;
          const int shift = j - p;
          const float* row = src + oy * Wo;
          for (int ox = lo; ox < hi; ++ox) dst[ox * s + shift] += row[ox];
        }
      }
    }
  }
}

Matrix Conv2d::forward(const Matrix& x) {
  if (x.cols() != in_.size()) throw std::invalid_argument("Conv2d: input size does not match");
  const auto batch = static_cast<int>(x.rows());
  Matrix y(batch, out_.size());
  cols_.resize(static_cast<std::size_t>(batch));
  for (int b = 0; b < batch; ++b) {
    im2col(x.row(b).data(), cols_[b]);
    // (K x Ckk) * (Ckk x HoWo): one GEMM per sample, written straight into the output row.
    Eigen::Map<Matrix> out(y.row(b).data(), out_.channels, out_.rows * out_.cols);
    out.noalias() = weight_.value * cols_[b];
    out.colwise() += bias_.value.transpose().col(0);
  }
  return y;
}

Matrix Conv2d::backward(const Matrix& dy) {
  const auto batch = static_cast<int>(dy.rows());
  Matrix dx(batch, in_.size());
  Matrix dcols;
  for (int b = 0; b < batch; ++b) {
    Eigen::Map<const Matrix> g(dy.row(b).data(), out_.channels, out_.rows * out_.cols);
    weight_.grad.noalias() += g * cols_[b].transpose();
    bias_.grad += g.rowwise().sum().transpose();
    dcols.noalias() = weight_.value.transpose() * g;
    col2im(dcols, dx.row(b).data());
  }
  return dx;
}

void Conv2d::backward_params(const Matrix& dy) {
  for (Eigen::Index b = 0; b < dy.rows(); ++b) {
    Eigen::Map<const Matrix> g(dy.row(b).data(), out_.channels, out_.rows * out_.cols);
    weight_.grad.noalias() += g * cols_[static_cast<std::size_t>(b)].transpose();
    bias_.grad += g.rowwise().sum().transpose();
  }
}

Linear::Linear(int in, int out, sim::Rng& rng) : in_(in), out_(out) {
  if (in <= 0 || out <= 0) throw std::invalid_argument("Linear: sizes must be positive");
  weight_ = {he_normal(out, in, in, rng), Matrix::Zero(out, in), "linear.weight"};
  bias_ = {Matrix::Zero(1, out), Matrix::Zero(1, out), "linear.bias"};
}

std::string Linear::describe() const { return fmt::format("Linear({} -> {})", in_, out_); }

Matrix Linear::forward(const Matrix& x) {
  if (x.cols() != in_) throw std::invalid_argument("Linear: input size does not match");
  x_ = x;
  Matrix y = x * weight_.value.transpose();
  y.rowwise() += bias_.value.row(0);
  return y;
}

Matrix Linear::backward(const Matrix& dy) {
  weight_.grad.noalias() += dy.transpose() * x_;
  bias_.grad += dy.colwise().sum();
  return dy * weight_.value;
}

void Linear::backward_params(const Matrix& dy) {
  weight_.grad.noalias() += dy.transpose() * x_;
  bias_.grad += dy.colwise().sum();
}

// The output is kept instead of a mask: y > 0 exactly where x > 0, and one pass makes both.
Matrix ReLU::forward(const Matrix& x) {
  y_ = x.cwiseMax(0.0f);
  return y_;
}

Matrix ReLU::backward(const Matrix& dy) { return (y_.array() > 0.0f).select(dy, 0.0f); }

}  // namespace railsan::nn
