#include "nn/layers.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#if defined(__x86_64__)
#include <cpuid.h>
#include <immintrin.h>
#endif

#include <fmt/format.h>

namespace railsan::nn {

float standard_normal(base::Rng& rng) { return static_cast<float>(rng.standard_normal()); }

namespace {
// He initialisation: N(0, 2 / fan_in), suited to ReLU networks.
Matrix he_normal(int rows, int cols, int fan_in, base::Rng& rng) {
  Matrix m(rows, cols);
  const float sd = std::sqrt(2.0f / static_cast<float>(fan_in));
  for (int i = 0; i < m.size(); ++i) m.data()[i] = sd * standard_normal(rng);
  return m;
}
}  // namespace

namespace {
// Rows of a few dozen floats, copied inline: the compiler would turn a plain loop into a call to
// memcpy per row (6% of the fast network's update in calls). No masked moves for the tail: AMD's
// AVX2 masked loads and stores are slow.
inline void copy_short(const float* __restrict src, float* __restrict dst, int n) {
  int i = 0;
#if defined(__AVX2__)
  for (; i + 8 <= n; i += 8) _mm256_storeu_ps(dst + i, _mm256_loadu_ps(src + i));
#endif
  for (; i < n; ++i) {
    dst[i] = src[i];
    asm("" ::: "memory");  // keeps the compiler from making this tail a memcpy call again
  }
}

// One image row into its phase rows and back, for any stride: phase column b holds count[b]
// columns, from column first[b] on, every stride-th, and starts at working[start[b]].
void split_row(const float* __restrict src, float* __restrict working, const gemm::Offset* start, const int* first,
               const int* count, int stride) {
  for (int b = 0; b < stride; ++b) {
    float* __restrict out = working + start[b];
    const float* in = src + first[b];
    for (int v = 0; v < count[b]; ++v) out[v] = in[v * stride];
  }
}

void merge_row(const float* __restrict working, const gemm::Offset* start, const int* first, const int* count,
               int stride, float* __restrict dst) {
  for (int b = 0; b < stride; ++b) {
    const float* __restrict in = working + start[b];
    float* out = dst + first[b];
    for (int v = 0; v < count[b]; ++v) out[v * stride] = in[v];
  }
}

// Scratch memory that the convolutions of a thread share (0: the wide output of a forward, 1: the
// widened output gradient, 2: the input gradient in the working layout): each is needed only
// within one call, so a network's layers reuse the same cache lines instead of keeping a
// megabyte each.
float* scratch(int which, std::size_t floats) {
  thread_local std::vector<float> buffers[3];
  std::vector<float>& b = buffers[which];
  if (b.size() < floats) b.resize(floats);
  return b.data();
}
}  // namespace

Conv2d::Conv2d(Shape in, int out_channels, int kernel, int stride, int padding, base::Rng& rng)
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
  // The padded input: a zero border of `padding` on every side, and on the far sides as much as
  // a kernel needs that overhangs the input (a 3 x 3 kernel of stride 2 on a 2 x 2 input sees one
  // row and column of zeros beyond it). Its phases round up to whole strides.
  padded_rows_ = std::max(in.rows + 2 * padding, (out_.rows - 1) * stride + kernel);
  padded_cols_ = std::max(in.cols + 2 * padding, (out_.cols - 1) * stride + kernel);
  phase_rows_ = (padded_rows_ + stride - 1) / stride;
  phase_cols_ = (padded_cols_ + stride - 1) / stride;
  wide_pixels_ = out_.rows * phase_cols_;
  // Output pixel (oy, ox) reads padded pixel (stride*oy + i, stride*ox + j), which is phase
  // (i % stride, j % stride) at (oy + i / stride, ox + j / stride): the working offset of (c, i, j)
  // plus oy * phase_cols_ + ox.
  for (int c = 0; c < in.channels; ++c)
    for (int i = 0; i < kernel; ++i)
      for (int j = 0; j < kernel; ++j) patch_offsets_.push_back(working_offset(c, i, j));
  weight_rows_ = gemm::strided(out_channels, fan_in);  // W(k, q) = w[k * Q + q]
  weight_cols_ = gemm::strided(fan_in, 1);
  channel_rows_ = gemm::strided(out_channels, wide_pixels_);
  // Input column x goes to phase column (x + padding) % stride: the first such column of each,
  // how many, and where each input row's part of it starts in the working copy.
  for (int b = 0; b < stride; ++b) {
    const int x0 = ((b - padding) % stride + stride) % stride;
    phase_first_.push_back(x0);
    phase_count_.push_back(x0 < in.cols ? (in.cols - x0 + stride - 1) / stride : 0);
  }
  for (int c = 0; c < in.channels; ++c)
    for (int y = 0; y < in.rows; ++y)
      for (int b = 0; b < stride; ++b) {
        const int x0 = phase_first_[static_cast<std::size_t>(b)];
        row_starts_.push_back(x0 < in.cols ? working_offset(c, y + padding, x0 + padding) : 0);
      }
}

std::string Conv2d::describe() const {
  return fmt::format("Conv2d({}->{}, {}x{}, stride {}, padding {}) -> {}x{}x{}", in_.channels, out_.channels, kernel_,
                     kernel_, stride_, padding_, out_.channels, out_.rows, out_.cols);
}

// The convolution as three products over the whole batch (Q = C*k*k patch elements, P the wide
// output pixels, K output channels):
//   forward   y(K, batch*P)  = W(K, Q) * patches(Q, batch*P)
//   weights   dW(K, Q)      += dy(K, batch*P) * patches(Q, batch*P)^T   (or dot products of runs)
//   input     dx            += col2im(W(K, Q)^T * dy(K, batch*P))
// where patches(q, (b, p)) = working[b][p + offset(q)]. In the polyphase working copy the wide
// pixels of an image are consecutive for every q, so the products read and write runs of memory:
// the patches are copied (not gathered) into the product's panels, and col2im adds whole runs.
// The tables for b images are the first entries of those for more: they only grow.
void Conv2d::prepare(int batch) {
  batch_ = batch;
  if (batch <= prepared_) return;
  prepared_ = batch;
  const gemm::Offset image = working_size();
  const gemm::Offset output = static_cast<gemm::Offset>(out_.channels) * wide_pixels_;
  image_starts_ = gemm::strided(batch, image);
  output_starts_ = gemm::strided(batch, output);
  corners_.resize(static_cast<std::size_t>(batch) * static_cast<std::size_t>(wide_pixels_));
  outputs_.resize(corners_.size());
  std::size_t n = 0;
  for (int b = 0; b < batch; ++b) {
    for (gemm::Offset p = 0; p < wide_pixels_; ++p, ++n) {
      corners_[n] = b * image + p;
      outputs_[n] = b * output + p;
    }
  }
}

Matrix Conv2d::forward(const Matrix& x) {
  if (x.cols() != in_.size()) throw std::invalid_argument("Conv2d: input size does not match");
  const auto batch = static_cast<int>(x.rows());
  // One working copy for single states (acting) and one for batches (learning), so that a robot
  // that acts between its updates does not make either anew. The places to_working does not
  // write (the border, the phases' overhang) are zeroed when a copy is made and stay zero.
  Matrix& working = batch == 1 ? single_ : padded_;
  if (working.rows() != batch || working.cols() != working_size()) working.setZero(batch, working_size());
  for (int b = 0; b < batch; ++b) to_working(x.row(b).data(), working.row(b).data());
  input_ = &working;
  prepare(batch);
  const int patch = static_cast<int>(weight_.value.cols());
  // y = bias + W * patches, as floats in the order of one product that starts from the bias.
  // Where the product's depth is one block (every layer of the fast network but the last) its
  // sums are written as they are and the bias added as the wide rows are cut to the output's:
  // the same floats (a + b is b + a), without a pass that fills the bias in first and a product
  // that reads it back. Deeper products add their blocks one after another to the bias.
  const bool bias_after = patch <= gemm::depth_block();
  const std::ptrdiff_t wide_row = static_cast<std::ptrdiff_t>(out_.channels) * wide_pixels_;
  float* y_wide = scratch(0, static_cast<std::size_t>(batch * wide_row));
  if (!bias_after) {
    for (int b = 0; b < batch; ++b) {
      for (int k = 0; k < out_.channels; ++k) {
        float* row = y_wide + b * wide_row + static_cast<std::ptrdiff_t>(k) * wide_pixels_;
        std::fill(row, row + wide_pixels_, bias_.value(0, k));
      }
    }
  }
  gemm::multiply(out_.channels, batch * wide_pixels_, patch,
                 {weight_.value.data(), weight_rows_.data(), weight_cols_.data()},
                 {input_->data(), corners_.data(), patch_offsets_.data()},
                 {y_wide, channel_rows_.data(), outputs_.data()}, !bias_after);
  Matrix y(batch, out_.size());
  for (int b = 0; b < batch; ++b) {
    const float* wide = y_wide + b * wide_row;
    float* out = y.row(b).data();
    for (int k = 0; k < out_.channels; ++k) {
      const float bias = bias_.value(0, k);
      for (int oy = 0; oy < out_.rows; ++oy, out += out_.cols) {
        const float* src = wide + static_cast<std::ptrdiff_t>(k) * wide_pixels_ + static_cast<std::ptrdiff_t>(oy) * phase_cols_;
        if (bias_after) {
          for (int j = 0; j < out_.cols; ++j) out[j] = src[j] + bias;
        } else {
          copy_short(src, out, out_.cols);
        }
      }
    }
  }
  return y;
}

float* Conv2d::widen(const Matrix& dy) {
  const auto batch = static_cast<int>(dy.rows());
  const int gap = phase_cols_ - out_.cols;
  float* wide = scratch(1, static_cast<std::size_t>(batch) * out_.channels * wide_pixels_);
  float* dst = wide;
  for (int b = 0; b < batch; ++b) {
    const float* src = dy.row(b).data();
    for (int k = 0; k < out_.channels; ++k)
      for (int oy = 0; oy < out_.rows; ++oy, src += out_.cols, dst += phase_cols_) {
        copy_short(src, dst, out_.cols);
        std::fill(dst + out_.cols, dst + out_.cols + gap, 0.0f);
      }
  }
  return wide;
}

void Conv2d::backward_params(const Matrix& dy) { weight_gradients(dy); }

const float* Conv2d::weight_gradients(const Matrix& dy) {
  const auto batch = static_cast<int>(dy.rows());
  if (input_ == nullptr || batch != batch_ || dy.cols() != out_.size()) throw std::invalid_argument("Conv2d: gradient does not match the last forward");
  const float* dy_wide = widen(dy);
  const int patch = static_cast<int>(weight_.value.cols());
  // dW(k, q) = sum over images b and wide pixels p of dy(k, b, p) * working(b, p + offset(q)): both
  // operands run along memory over an image's pixels. Where dW is small and the runs long (the
  // fast network's first layer: 16 x 36 over runs of 483), each value is a dot product read in
  // place; the blocked product would spend more on transposing both operands into its panels
  // than on the products (measured 2.2x slower there). Elsewhere the blocked product is faster
  // (1.5-5x on the fast and paper networks' other layers, whose dW is 4608 values or more).
  const bool dot = static_cast<long>(out_.channels) * patch <= kDotMaxWeights && wide_pixels_ >= kDotMinRun;
  if (dot) {
    gemm::multiply_runs(out_.channels, patch, batch, wide_pixels_,
                        {dy_wide, channel_rows_.data(), output_starts_.data()},
                        {input_->data(), patch_offsets_.data(), image_starts_.data()},
                        {weight_.grad.data(), weight_rows_.data(), weight_cols_.data()}, !weight_.stale);
  } else {
    gemm::multiply(out_.channels, patch, batch * wide_pixels_, {dy_wide, channel_rows_.data(), outputs_.data()},
                   {input_->data(), patch_offsets_.data(), corners_.data()},
                   {weight_.grad.data(), weight_rows_.data(), weight_cols_.data()}, !weight_.stale);
  }
  weight_.stale = false;
  if (bias_.stale) bias_.grad.setZero();
  bias_.stale = false;
  const int pixels = out_.rows * out_.cols;
  for (int b = 0; b < batch; ++b) {
    Eigen::Map<const Matrix> g(dy.row(b).data(), out_.channels, pixels);
    bias_.grad += g.rowwise().sum().transpose();
  }
  return dy_wide;
}

Matrix Conv2d::backward(const Matrix& dy) {
  const float* dy_wide = weight_gradients(dy);  // checks dy and widens it
  const auto batch = static_cast<int>(dy.rows());
  const int patch = static_cast<int>(weight_.value.cols());
  const std::size_t working = static_cast<std::size_t>(working_size());
  float* dx_working = scratch(2, static_cast<std::size_t>(batch) * working);
  std::fill(dx_working, dx_working + static_cast<std::size_t>(batch) * working, 0.0f);
  gemm::multiply(patch, batch * wide_pixels_, out_.channels,
                 {weight_.value.data(), weight_cols_.data(), weight_rows_.data()},
                 {dy_wide, outputs_.data(), channel_rows_.data()},
                 {dx_working, patch_offsets_.data(), corners_.data()}, true);
  Matrix dx(batch, in_.size());
  for (int b = 0; b < batch; ++b) from_working(dx_working + b * static_cast<std::ptrdiff_t>(working), dx.row(b).data());
  return dx;
}

// Pixel (c, y, x) of the padded input (y, x counted from the border's corner) in the working
// copy: phase (y % stride, x % stride), channel c, at (y / stride, x / stride).
gemm::Offset Conv2d::working_offset(int c, int y, int x) const {
  const gemm::Offset phase = static_cast<gemm::Offset>(y % stride_) * stride_ + x % stride_;
  return ((phase * in_.channels + c) * phase_rows_ + y / stride_) * phase_cols_ + x / stride_;
}

// The phases, and past them the reach of the last wide pixels' patches: the columns of a wide
// row past out_.cols read on into the next row, and on the last row of the last phase up to
// (kernel - 1) / stride values beyond it (zeros, multiplied by zero gradients in backward).
gemm::Offset Conv2d::working_size() const {
  return static_cast<gemm::Offset>(stride_) * stride_ * in_.channels * phase_rows_ * phase_cols_ + kernel_;
}


namespace {
// Stride 2: the even columns of a row to `even`, the odd ones to `odd` (and back), sixteen at a
// time with AVX2 shuffles, the rest one by one.
inline void deinterleave(const float* __restrict src, int cols, float* __restrict even, float* __restrict odd) {
  int x = 0;
#if defined(__AVX2__)
  for (; x + 16 <= cols; x += 16) {
    const __m256 a = _mm256_loadu_ps(src + x), b = _mm256_loadu_ps(src + x + 8);
    // shuffle_ps picks within 128-bit halves: a0 a2 b0 b2 | a4 a6 b4 b6, then the 64-bit
    // quarters in order 0 2 1 3: a0 a2 a4 a6 b0 b2 b4 b6.
    _mm256_storeu_ps(even + x / 2, _mm256_castpd_ps(_mm256_permute4x64_pd(_mm256_castps_pd(_mm256_shuffle_ps(a, b, 0x88)), 0xD8)));
    _mm256_storeu_ps(odd + x / 2, _mm256_castpd_ps(_mm256_permute4x64_pd(_mm256_castps_pd(_mm256_shuffle_ps(a, b, 0xDD)), 0xD8)));
  }
#endif
  for (; x + 1 < cols; x += 2) even[x / 2] = src[x], odd[x / 2] = src[x + 1];
  if (x < cols) even[x / 2] = src[x];
}

inline void interleave(const float* __restrict even, const float* __restrict odd, int cols, float* __restrict dst) {
  int x = 0;
#if defined(__AVX2__)
  for (; x + 16 <= cols; x += 16) {
    const __m256 e = _mm256_loadu_ps(even + x / 2), o = _mm256_loadu_ps(odd + x / 2);
    // e0 o0 e1 o1 | e4 o4 e5 o5 and e2 o2 e3 o3 | e6 o6 e7 o7, then the halves in order.
    const __m256 lo = _mm256_unpacklo_ps(e, o), hi = _mm256_unpackhi_ps(e, o);
    _mm256_storeu_ps(dst + x, _mm256_permute2f128_ps(lo, hi, 0x20));
    _mm256_storeu_ps(dst + x + 8, _mm256_permute2f128_ps(lo, hi, 0x31));
  }
#endif
  for (; x + 1 < cols; x += 2) dst[x] = even[x / 2], dst[x + 1] = odd[x / 2];
  if (x < cols) dst[x] = even[x / 2];
}
}  // namespace

void Conv2d::to_working(const float* image, float* working) const {
  const float* src = image;
  const gemm::Offset* start = row_starts_.data();
  for (int row = 0; row < in_.channels * in_.rows; ++row, src += in_.cols, start += stride_) {
    if (stride_ == 1) {
      copy_short(src, working + start[0], in_.cols);
    } else if (stride_ == 2) {
      // The even columns go to phase column padding % 2, the odd ones to the other.
      deinterleave(src, in_.cols, working + start[padding_ % 2], working + start[1 - padding_ % 2]);
    } else {
      split_row(src, working, start, phase_first_.data(), phase_count_.data(), stride_);
    }
  }
}

void Conv2d::from_working(const float* working, float* image) const {
  float* dst = image;
  const gemm::Offset* start = row_starts_.data();
  for (int row = 0; row < in_.channels * in_.rows; ++row, dst += in_.cols, start += stride_) {
    if (stride_ == 1) {
      copy_short(working + start[0], dst, in_.cols);
    } else if (stride_ == 2) {
      interleave(working + start[padding_ % 2], working + start[1 - padding_ % 2], in_.cols, dst);
    } else {
      merge_row(working, start, phase_first_.data(), phase_count_.data(), stride_, dst);
    }
  }
}

Linear::Linear(int in, int out, base::Rng& rng) : in_(in), out_(out) {
  if (in <= 0 || out <= 0) throw std::invalid_argument("Linear: sizes must be positive");
  weight_ = {he_normal(out, in, in, rng), Matrix::Zero(out, in), "linear.weight"};
  bias_ = {Matrix::Zero(1, out), Matrix::Zero(1, out), "linear.bias"};
  weight_rows_ = gemm::strided(out, in);  // W(o, i) = w[o * in + i]
  inputs_ = gemm::strided(in, 1);
  outputs_ = gemm::strided(out, 1);
}

// The tables for b rows are the first entries of those for more: they only grow.
void Linear::prepare(int batch) {
  if (batch <= batch_) return;
  batch_ = batch;
  in_rows_ = gemm::strided(batch, in_);
  out_rows_ = gemm::strided(batch, out_);
}

std::string Linear::describe() const { return fmt::format("Linear({} -> {})", in_, out_); }

namespace {
bool half_supported() {
#if defined(__x86_64__)
  __builtin_cpu_init();
  // F16C from CPUID (leaf 1, ECX bit 29): clang's __builtin_cpu_supports does not know "f16c".
  unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
  const bool f16c = __get_cpuid(1, &eax, &ebx, &ecx, &edx) && (ecx & bit_F16C) != 0;
  return f16c && __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
  return false;
#endif
}
}  // namespace

#if defined(__x86_64__)
__attribute__((target("f16c,avx2,fma"))) void Linear::to_half(const float* w, std::uint16_t* h, Eigen::Index n) {
  Eigen::Index i = 0;
  for (; i + 8 <= n; i += 8) {
    _mm_storeu_si128(reinterpret_cast<__m128i*>(h + i), _mm256_cvtps_ph(_mm256_loadu_ps(w + i), _MM_FROUND_TO_NEAREST_INT));
  }
  // Not _cvtss_sh: clang's is a macro with a compound literal, which -Wpedantic refuses in C++.
  for (; i < n; ++i) {
    h[i] = static_cast<std::uint16_t>(_mm_extract_epi16(_mm_cvtps_ph(_mm_set_ss(w[i]), _MM_FROUND_TO_NEAREST_INT), 0));
  }
}

// y[o] += sum_i W[o][i] x[i], four rows at a time (x is read once per four rows, W once).
__attribute__((target("f16c,avx2,fma"))) void Linear::half_matrix_vector(const std::uint16_t* w, int rows, int cols,
                                                                       const float* x, float* y) {
  int o = 0;
  for (; o + 4 <= rows; o += 4) {
    const std::uint16_t* r0 = w + static_cast<std::ptrdiff_t>(o) * cols;
    const std::uint16_t *r1 = r0 + cols, *r2 = r1 + cols, *r3 = r2 + cols;
    __m256 a0 = _mm256_setzero_ps(), a1 = a0, a2 = a0, a3 = a0;
    int i = 0;
    for (; i + 8 <= cols; i += 8) {
      const __m256 xv = _mm256_loadu_ps(x + i);
      a0 = _mm256_fmadd_ps(_mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(r0 + i))), xv, a0);
      a1 = _mm256_fmadd_ps(_mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(r1 + i))), xv, a1);
      a2 = _mm256_fmadd_ps(_mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(r2 + i))), xv, a2);
      a3 = _mm256_fmadd_ps(_mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(r3 + i))), xv, a3);
    }
    float s[4][8];
    _mm256_storeu_ps(s[0], a0), _mm256_storeu_ps(s[1], a1), _mm256_storeu_ps(s[2], a2), _mm256_storeu_ps(s[3], a3);
    const std::uint16_t* rs[4] = {r0, r1, r2, r3};
    for (int r = 0; r < 4; ++r) {
      float sum = 0.0f;
      for (int j = 0; j < 8; ++j) sum += s[r][j];
      for (int j = i; j < cols; ++j) sum += _cvtsh_ss(rs[r][j]) * x[j];
      y[o + r] += sum;
    }
  }
  for (; o < rows; ++o) {
    const std::uint16_t* r = w + static_cast<std::ptrdiff_t>(o) * cols;
    float sum = 0.0f;
    for (int i = 0; i < cols; ++i) sum += _cvtsh_ss(r[i]) * x[i];
    y[o] += sum;
  }
}

// The same with sixteen lanes, where the CPU has AVX-512.
__attribute__((target("avx512f,f16c,avx2,fma"))) void Linear::half_matrix_vector_avx512(const std::uint16_t* w, int rows,
                                                                                      int cols, const float* x, float* y) {
  int o = 0;
  for (; o + 4 <= rows; o += 4) {
    const std::uint16_t* r0 = w + static_cast<std::ptrdiff_t>(o) * cols;
    const std::uint16_t *r1 = r0 + cols, *r2 = r1 + cols, *r3 = r2 + cols;
    __m512 a0 = _mm512_setzero_ps(), a1 = a0, a2 = a0, a3 = a0;
    int i = 0;
    for (; i + 16 <= cols; i += 16) {
      const __m512 xv = _mm512_loadu_ps(x + i);
      a0 = _mm512_fmadd_ps(_mm512_cvtph_ps(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(r0 + i))), xv, a0);
      a1 = _mm512_fmadd_ps(_mm512_cvtph_ps(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(r1 + i))), xv, a1);
      a2 = _mm512_fmadd_ps(_mm512_cvtph_ps(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(r2 + i))), xv, a2);
      a3 = _mm512_fmadd_ps(_mm512_cvtph_ps(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(r3 + i))), xv, a3);
    }
    float sums[4] = {_mm512_reduce_add_ps(a0), _mm512_reduce_add_ps(a1), _mm512_reduce_add_ps(a2), _mm512_reduce_add_ps(a3)};
    const std::uint16_t* rs[4] = {r0, r1, r2, r3};
    for (int r = 0; r < 4; ++r) {
      for (int j = i; j < cols; ++j) sums[r] += _cvtsh_ss(rs[r][j]) * x[j];
      y[o + r] += sums[r];
    }
  }
  if (o < rows) half_matrix_vector(w + static_cast<std::ptrdiff_t>(o) * cols, rows - o, cols, x, y + o);
}
#else
void Linear::half_matrix_vector_avx512(const std::uint16_t*, int, int, const float*, float*) {}
void Linear::to_half(const float*, std::uint16_t*, Eigen::Index) {}
void Linear::half_matrix_vector(const std::uint16_t*, int, int, const float*, float*) {}
#endif

bool Linear::set_half_inference(bool on) {
  if (on && !half_supported()) return false;
  half_ = on;
  if (!on) std::vector<std::uint16_t>().swap(half_weights_);
  return true;
}

// y(batch, out) = x(batch, in) * W(out, in)^T + b; dW += dy^T * x; dx = dy * W. A single state is
// a matrix-vector product, bound by reading W (Eigen's is as good as any); batches run on gemm.
Matrix Linear::forward(const Matrix& x) {
  if (x.cols() != in_) throw std::invalid_argument("Linear: input size does not match");
  x_ = &x;
  const auto batch = static_cast<int>(x.rows());
  Matrix y(batch, out_);
  y.rowwise() = bias_.value.row(0);
  if (batch == 1 && half_) {
    if (half_weights_.empty() || half_version_ != weight_.version) {
      half_weights_.resize(weight_count());
      to_half(weight_.value.data(), half_weights_.data(), weight_.value.size());
      half_version_ = weight_.version;
    }
    if (gemm::current() == gemm::Kernel::kAvx512) {
      half_matrix_vector_avx512(half_weights_.data(), out_, in_, x.data(), y.data());
    } else {
      half_matrix_vector(half_weights_.data(), out_, in_, x.data(), y.data());
    }
    return y;
  }
  if (batch == 1) {
    y.noalias() += x * weight_.value.transpose();
    return y;
  }
  prepare(batch);
  gemm::multiply(batch, out_, in_, {x.data(), in_rows_.data(), inputs_.data()},
                 {weight_.value.data(), weight_rows_.data(), inputs_.data()}, {y.data(), out_rows_.data(), outputs_.data()},
                 true);
  return y;
}

void Linear::backward_params(const Matrix& dy) {
  const auto batch = static_cast<int>(dy.rows());
  if (x_ == nullptr || dy.cols() != out_ || batch != x_->rows()) {
    throw std::invalid_argument("Linear: gradient does not match the last forward");
  }
  prepare(batch);
  gemm::multiply(out_, in_, batch, {dy.data(), outputs_.data(), out_rows_.data()}, {x_->data(), inputs_.data(), in_rows_.data()},
                 {weight_.grad.data(), weight_rows_.data(), inputs_.data()}, !weight_.stale);
  weight_.stale = false;
  if (bias_.stale) {
    bias_.grad = dy.colwise().sum();
  } else {
    bias_.grad += dy.colwise().sum();
  }
  bias_.stale = false;
}

Matrix Linear::backward(const Matrix& dy) {
  backward_params(dy);  // checks dy and prepares the batch's tables
  const auto batch = static_cast<int>(dy.rows());
  Matrix dx(batch, in_);
  gemm::multiply(batch, in_, out_, {dy.data(), out_rows_.data(), outputs_.data()},
                 {weight_.value.data(), inputs_.data(), weight_rows_.data()}, {dx.data(), in_rows_.data(), inputs_.data()},
                 false);
  return dx;
}

Matrix ReLU::forward(const Matrix& x) {
  x_ = &x;
  return x.cwiseMax(0.0f);
}

Matrix ReLU::backward(const Matrix& dy) {
  if (x_ == nullptr || dy.rows() != x_->rows() || dy.cols() != x_->cols()) {
    throw std::invalid_argument("ReLU: gradient does not match the last forward");
  }
  return (x_->array() > 0.0f).select(dy, 0.0f);
}

}  // namespace railsan::nn

namespace railsan::nn {

Matrix dueling_combine(const Matrix& value, const Matrix& advantage) {
  if (value.cols() != 1 || value.rows() != advantage.rows()) {
    throw std::invalid_argument("dueling_combine: value must be batch x 1 beside a batch x actions advantage");
  }
  Matrix q(advantage.rows(), advantage.cols());
  for (Eigen::Index i = 0; i < q.rows(); ++i) {
    const float shift = value(i, 0) - advantage.row(i).mean();
    q.row(i) = advantage.row(i).array() + shift;
  }
  return q;
}

void dueling_gradients(const Matrix& dq, Matrix& dvalue, Matrix& dadvantage) {
  dvalue.resize(dq.rows(), 1);
  dadvantage.resize(dq.rows(), dq.cols());
  for (Eigen::Index i = 0; i < dq.rows(); ++i) {
    const float sum = dq.row(i).sum();
    dvalue(i, 0) = sum;
    dadvantage.row(i) = dq.row(i).array() - sum / static_cast<float>(dq.cols());
  }
}

DuelingHead::DuelingHead(int in, int hidden, int actions, base::Rng& rng)
    : in_(in),
      hidden_(hidden),
      actions_(actions),
      value_hidden_(in, hidden, rng),
      value_out_(hidden, 1, rng),
      advantage_hidden_(in, hidden, rng),
      advantage_out_(hidden, actions, rng),
      value_relu_(Shape{hidden, 1, 1}),
      advantage_relu_(Shape{hidden, 1, 1}) {}

Matrix DuelingHead::forward(const Matrix& x) {
  value_pre_ = value_hidden_.forward(x);
  value_act_ = value_relu_.forward(value_pre_);
  advantage_pre_ = advantage_hidden_.forward(x);
  advantage_act_ = advantage_relu_.forward(advantage_pre_);
  return dueling_combine(value_out_.forward(value_act_), advantage_out_.forward(advantage_act_));
}

Matrix DuelingHead::stream_gradients(const Matrix& dy, bool input_gradient) {
  if (dy.cols() != actions_ || dy.rows() != value_act_.rows()) {
    throw std::invalid_argument("DuelingHead: gradient does not match the last forward");
  }
  Matrix dvalue, dadvantage;
  dueling_gradients(dy, dvalue, dadvantage);
  const Matrix dv_hidden = value_relu_.backward(value_out_.backward(dvalue));
  const Matrix da_hidden = advantage_relu_.backward(advantage_out_.backward(dadvantage));
  if (!input_gradient) {
    value_hidden_.backward_params(dv_hidden);
    advantage_hidden_.backward_params(da_hidden);
    return {};
  }
  // Both streams read the same features: their input gradients add.
  Matrix dx = value_hidden_.backward(dv_hidden);
  dx += advantage_hidden_.backward(da_hidden);
  return dx;
}

Matrix DuelingHead::backward(const Matrix& dy) { return stream_gradients(dy, true); }

void DuelingHead::backward_params(const Matrix& dy) { stream_gradients(dy, false); }

std::vector<Param*> DuelingHead::params() {
  std::vector<Param*> all;
  for (Layer* l : std::initializer_list<Layer*>{&value_hidden_, &value_out_, &advantage_hidden_, &advantage_out_}) {
    for (Param* p : l->params()) all.push_back(p);
  }
  return all;
}

std::string DuelingHead::describe() const {
  return fmt::format("Dueling(V: {} -> {} -> 1, A: {} -> {} -> {})", in_, hidden_, in_, hidden_, actions_);
}

}  // namespace railsan::nn
