#pragma once
// A small neural-network library on Eigen for the DQN agents: batched forward and backward passes
// of Conv2d, ReLU, Linear and Flatten, MSE and Huber losses, Adam, He initialisation. Deterministic
// for a seed; single-threaded (one Eigen thread per agent process).
//
// Every activation is a row-major matrix with one row per sample; an image of C channels, H rows
// and W columns is stored channel-major in a row (C*H*W values). The products run on the blocked
// kernels of nn/gemm.h, one product per layer for the whole batch.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "nn/gemm.h"
#include "base/rng.h"

namespace railsan::nn {

using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct Shape {
  int channels = 1, rows = 1, cols = 1;
  int size() const { return channels * rows * cols; }
  friend bool operator==(const Shape&, const Shape&) = default;
};

// A trainable tensor and its gradient (accumulated by backward, cleared by zero_grad). After an
// optimiser step the gradient is `stale`: it counts as zero and the next backward writes it
// instead of adding to it, which saves the step a pass that writes zeros and the next backward
// one that reads them (the paper network's dense layer has 5.3 M weights).
struct Param {
  Matrix value;
  Matrix grad;
  std::string name;
  bool stale = false;
  // Counts writes to `value` by the optimiser, target syncs and checkpoint loads (anything else
  // that writes it must count too, or a half-precision copy of it goes stale: Linear).
  std::uint64_t version = 0;
};

class Layer {
 public:
  virtual ~Layer() = default;
  virtual Shape output_shape() const = 0;
  // x: batch x input size. A layer may keep a reference to x for backward, so x must stay alive
  // and unchanged until then (Network keeps every layer's input).
  virtual Matrix forward(const Matrix& x) = 0;
  // dy: batch x output size, for the last forward; accumulates parameter gradients, returns dx.
  virtual Matrix backward(const Matrix& dy) = 0;
  // The same parameter gradients as backward, without dx: for the first layer, whose input (the
  // state) needs no gradient. Conv2d and Linear skip a product (and Conv2d its col2im).
  virtual void backward_params(const Matrix& dy) { backward(dy); }
  virtual std::vector<Param*> params() { return {}; }
  virtual std::string describe() const = 0;
};

class Conv2d final : public Layer {
 public:
  Conv2d(Shape in, int out_channels, int kernel, int stride, int padding, base::Rng& rng);
  Shape output_shape() const override { return out_; }
  Matrix forward(const Matrix& x) override;
  Matrix backward(const Matrix& dy) override;
  void backward_params(const Matrix& dy) override;
  std::vector<Param*> params() override { return {&weight_, &bias_}; }
  std::string describe() const override;

 private:
  // The batch's offset tables (rebuilt when the batch size changes).
  void prepare(int batch);
  // The working copy of an input image (see the constructor) and back.
  gemm::Offset working_offset(int c, int y, int x) const;
  gemm::Offset working_size() const;
  void to_working(const float* image, float* working) const;
  void from_working(const float* working, float* image) const;
  // dy (batch x out_.size()) into wide rows, zero in the columns past out_.cols (thread scratch).
  float* widen(const Matrix& dy);
  // backward_params' work; returns the widened dy, which backward's input gradient reads too.
  const float* weight_gradients(const Matrix& dy);
  Shape in_, out_;
  int kernel_, stride_, padding_;
  int padded_rows_ = 0, padded_cols_ = 0;
  // The working copy splits the padded image into stride x stride phases (polyphase): phase
  // (a, b) holds the pixels (stride*u + a, stride*v + b) as a phase_rows_ x phase_cols_ image.
  // A kernel element then reads, for the output pixels of a row, consecutive pixels of one
  // phase. Output pixels are counted in wide rows of phase_cols_ (>= out_.cols) so that a whole
  // image's outputs read one contiguous run per kernel element; the columns past out_.cols are
  // computed and dropped (their gradients are zero).
  int phase_rows_ = 0, phase_cols_ = 0, wide_pixels_ = 0;
  Param weight_;  // out_channels x (in_channels * kernel * kernel), a row per output channel
  Param bias_;    // 1 x out_channels
  // The working copies of single states and of batches (batch x working_size()), and the one
  // the last forward made (null before one).
  Matrix single_, padded_;
  const Matrix* input_ = nullptr;
  // A patch element q = (c, i, j) of the kernel: its offset from the patch's corner in the
  // working copy.
  std::vector<gemm::Offset> patch_offsets_;
  // Per phase column b: the first input column that goes there and how many do; per input row
  // (c, y) and b, where that row's part of phase column b starts in the working copy.
  std::vector<int> phase_first_, phase_count_;
  std::vector<gemm::Offset> row_starts_;
  std::vector<gemm::Offset> weight_rows_, weight_cols_, channel_rows_;  // k * Q, q and k * wide_pixels_
  // Per (sample, wide pixel), in batch order: the patch corner in padded_, and the place in a
  // wide output row.
  int batch_ = -1, prepared_ = 0;  // the last forward's batch; the batch the tables cover
  std::vector<gemm::Offset> corners_, outputs_;
  std::vector<gemm::Offset> image_starts_, output_starts_;  // per sample: b * working_size(), b * K * P
  // The weight gradient as dot products of runs (gemm::multiply_runs) where it has at most this
  // many values and an image at least this many wide pixels (see backward_params).
  static constexpr long kDotMaxWeights = 1024;
  static constexpr int kDotMinRun = 256;
};

class Linear final : public Layer {
 public:
  Linear(int in, int out, base::Rng& rng);
  Shape output_shape() const override { return {out_, 1, 1}; }
  Matrix forward(const Matrix& x) override;
  Matrix backward(const Matrix& dy) override;
  void backward_params(const Matrix& dy) override;
  std::vector<Param*> params() override { return {&weight_, &bias_}; }
  std::string describe() const override;
  // Single states with the weights in half precision (IEEE binary16, sums in float): half the
  // bytes of a matrix-vector product that is bound by reading them. The copy is remade at the
  // first single-state forward after the weights' version changes. False, and no change, where
  // the CPU lacks F16C and AVX2.
  bool set_half_inference(bool on);
  bool half_inference() const { return half_; }
  std::size_t weight_count() const { return static_cast<std::size_t>(in_) * static_cast<std::size_t>(out_); }

 private:
  void prepare(int batch);  // the batch's offset tables (rebuilt when the batch size changes)
  static void to_half(const float* w, std::uint16_t* h, Eigen::Index n);
  static void half_matrix_vector(const std::uint16_t* w, int rows, int cols, const float* x, float* y);
  static void half_matrix_vector_avx512(const std::uint16_t* w, int rows, int cols, const float* x, float* y);
  int in_, out_;
  bool half_ = false;
  std::vector<std::uint16_t> half_weights_;  // empty until the first single state in half precision
  std::uint64_t half_version_ = 0;           // the weights' version that half_weights_ holds
  std::vector<gemm::Offset> weight_rows_, inputs_, outputs_;  // o * in, i and o
  int batch_ = -1;  // the batch the tables cover
  std::vector<gemm::Offset> in_rows_, out_rows_;  // b * in and b * out
  Param weight_;  // out x in
  Param bias_;    // 1 x out
  const Matrix* x_ = nullptr;  // the last forward's input
};

class ReLU final : public Layer {
 public:
  explicit ReLU(Shape shape) : shape_(shape) {}
  Shape output_shape() const override { return shape_; }
  Matrix forward(const Matrix& x) override;
  Matrix backward(const Matrix& dy) override;
  std::string describe() const override { return "ReLU"; }

 private:
  Shape shape_;
  const Matrix* x_ = nullptr;  // the last forward's input: the gradient passes where it is > 0
};

// Rows are already flat: Flatten only changes the shape that the next layer sees.
class Flatten final : public Layer {
 public:
  explicit Flatten(Shape in) : in_(in) {}
  Shape output_shape() const override { return {in_.size(), 1, 1}; }
  Matrix forward(const Matrix& x) override { return x; }
  Matrix backward(const Matrix& dy) override { return dy; }
  std::string describe() const override { return "Flatten"; }

 private:
  Shape in_;
};

// The dueling combination (Wang et al. 2016, Eq. 9): Q(s, a) = V(s) + A(s, a) - mean_a' A(s, a').
// value: batch x 1, advantage: batch x actions; returns batch x actions.
Matrix dueling_combine(const Matrix& value, const Matrix& advantage);
// Its gradients for dq (batch x actions): dV = sum_a dq_a, dA_a = dq_a - mean_a' dq_a'.
void dueling_gradients(const Matrix& dq, Matrix& dvalue, Matrix& dadvantage);

// A dueling head on the shared layers' features: a value stream (Linear in -> hidden, ReLU,
// Linear hidden -> 1) and an advantage stream (Linear in -> hidden, ReLU, Linear hidden ->
// actions), combined by dueling_combine. Parameters: the value stream's, then the advantage's.
class DuelingHead final : public Layer {
 public:
  DuelingHead(int in, int hidden, int actions, base::Rng& rng);
  Shape output_shape() const override { return {actions_, 1, 1}; }
  Matrix forward(const Matrix& x) override;
  Matrix backward(const Matrix& dy) override;
  void backward_params(const Matrix& dy) override;
  std::vector<Param*> params() override;
  std::string describe() const override;

 private:
  Matrix stream_gradients(const Matrix& dy, bool input_gradient);
  int in_, hidden_, actions_;
  Linear value_hidden_, value_out_, advantage_hidden_, advantage_out_;
  ReLU value_relu_, advantage_relu_;
  // The last forward's intermediate activations, which the sub-layers keep references to.
  Matrix value_pre_, value_act_, advantage_pre_, advantage_act_;
};

// Draws N(0, 1) values from the simulation's generator (Box-Muller), for He initialisation.
float standard_normal(base::Rng& rng);

}  // namespace railsan::nn
