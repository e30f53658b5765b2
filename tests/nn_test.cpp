// The network library: each layer's gradients against finite differences, forward passes against
// direct (loop) computations, the losses and Adam against hand-computed values.
#include <cmath>
#include <functional>

#include <gtest/gtest.h>

#include "nn/network.h"

namespace railsan::nn {
namespace {

Matrix random_matrix(int rows, int cols, base::Rng& rng, float scale = 1.0f) {
  Matrix m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = scale * standard_normal(rng);
  return m;
}

// A scalar of the layer's output, L = sum(y .* r), whose gradient with respect to y is r.
double probe(Layer& layer, const Matrix& x, const Matrix& r) {
  return static_cast<double>(layer.forward(x).cwiseProduct(r).sum());
}

// Checks dL/dx and dL/dparams from backward() against central differences (in float, so h is
// not tiny and the tolerance is relative).
void check_gradients(Layer& layer, Matrix x, base::Rng& rng) {
  const Shape out = layer.output_shape();
  const Matrix r = random_matrix(static_cast<int>(x.rows()), out.size(), rng);
  for (Param* p : layer.params()) p->grad.setZero();
  layer.forward(x);
  const Matrix dx = layer.backward(r);
  const float h = 1e-2f;
  auto close = [](double analytic, double numeric) {
    return std::fabs(analytic - numeric) <= 2e-2 * std::max({1.0, std::fabs(analytic), std::fabs(numeric)});
  };
  for (Eigen::Index i = 0; i < x.size(); i += std::max<Eigen::Index>(1, x.size() / 40)) {
    const float keep = x.data()[i];
    x.data()[i] = keep + h;
    const double up = probe(layer, x, r);
    x.data()[i] = keep - h;
    const double down = probe(layer, x, r);
    x.data()[i] = keep;
    EXPECT_TRUE(close(dx.data()[i], (up - down) / (2 * h))) << layer.describe() << " dx[" << i << "] " << dx.data()[i]
                                                            << " vs " << (up - down) / (2 * h);
  }
  for (Param* p : layer.params()) {
    const Matrix grad = p->grad;
    for (Eigen::Index i = 0; i < p->value.size(); i += std::max<Eigen::Index>(1, p->value.size() / 40)) {
      const float keep = p->value.data()[i];
      p->value.data()[i] = keep + h;
      const double up = probe(layer, x, r);
      p->value.data()[i] = keep - h;
      const double down = probe(layer, x, r);
      p->value.data()[i] = keep;
      EXPECT_TRUE(close(grad.data()[i], (up - down) / (2 * h)))
          << layer.describe() << " " << p->name << "[" << i << "] " << grad.data()[i] << " vs " << (up - down) / (2 * h);
    }
  }
}

TEST(Conv2dLayer, OutputSizeFollowsKernelStrideAndPadding) {
  base::Rng rng(1);
  // The paper network on the 2 x 100 x 172 state: 8x8/4 -> 24 x 42, 4x4/2 -> 11 x 20, 3x3/1 -> 9 x 18.
  Conv2d c1({2, 100, 172}, 32, 8, 4, 0, rng);
  EXPECT_EQ(c1.output_shape(), (Shape{32, 24, 42}));
  Conv2d c2(c1.output_shape(), 64, 4, 2, 0, rng);
  EXPECT_EQ(c2.output_shape(), (Shape{64, 11, 20}));
  Conv2d c3(c2.output_shape(), 64, 3, 1, 0, rng);
  EXPECT_EQ(c3.output_shape(), (Shape{64, 9, 18}));
  Conv2d padded({1, 5, 5}, 1, 3, 1, 1, rng);
  EXPECT_EQ(padded.output_shape(), (Shape{1, 5, 5}));
  EXPECT_THROW(Conv2d({1, 3, 3}, 1, 5, 1, 0, rng), std::invalid_argument);
}

// Every (kernel, stride, padding) the im2col path treats differently: padding on both sides,
// stride 1 (copied rows) and larger strides, a kernel wider than the padding, no padding.
TEST(Conv2dLayer, ForwardEqualsADirectConvolution) {
  struct Case {
    int kernel, stride, padding;
  };
  for (const Case cs : {Case{3, 2, 1}, Case{3, 1, 1}, Case{3, 1, 2}, Case{4, 3, 2}, Case{2, 1, 0}, Case{5, 4, 0},
                        Case{8, 4, 0}}) {  // the last overhangs the 7 x 6 input: zeros beyond it
    SCOPED_TRACE(testing::Message() << "kernel " << cs.kernel << " stride " << cs.stride << " padding " << cs.padding);
    base::Rng rng(2);
    const Shape in{2, 7, 6};
    Conv2d conv(in, 3, cs.kernel, cs.stride, cs.padding, rng);
    Param& b = *conv.params()[1];
    b.value << 0.25f, -0.5f, 1.0f;
    const Matrix x = random_matrix(2, in.size(), rng);
    Matrix y = conv.forward(x);
    const Param& w = *conv.params()[0];
    const Shape out = conv.output_shape();
    const int k = cs.kernel;
    for (int n = 0; n < 2; ++n)
      for (int o = 0; o < out.channels; ++o)
        for (int oy = 0; oy < out.rows; ++oy)
          for (int ox = 0; ox < out.cols; ++ox) {
            double sum = b.value(0, o);
            for (int c = 0; c < in.channels; ++c)
              for (int i = 0; i < k; ++i)
                for (int j = 0; j < k; ++j) {
                  const int yy = oy * cs.stride - cs.padding + i, xx = ox * cs.stride - cs.padding + j;
                  if (yy < 0 || yy >= in.rows || xx < 0 || xx >= in.cols) continue;
                  sum += w.value(o, (c * k + i) * k + j) * x(n, (c * in.rows + yy) * in.cols + xx);
                }
            EXPECT_NEAR(y(n, (o * out.rows + oy) * out.cols + ox), sum, 1e-4);
          }
  }
}

// The layer's products read its polyphase working copy in wide rows. Two independent routes:
// the forward must be bitwise the product of W with an explicit im2col matrix built by loops
// (the same sums in the same order, so a network's outputs, and a shipped team's episodes, do not
// move with the layout); the gradients must match sums in double precision over the plain image.
// The shapes are the fast and small networks' layers, the paper network's first one, and odd
// ones (a stride of 3, a kernel overhanging the input, padding wider than the kernel's reach),
// on every micro-kernel this CPU runs.
struct ConvCase {
  Shape in;
  int out_channels, kernel, stride, padding;
};

// patches(q, (b, p)) by loops over the unpadded image: zero where the kernel leaves it.
Matrix explicit_patches(const ConvCase& cs, const Shape& out, const Matrix& x) {
  const int k = cs.kernel, q_count = cs.in.channels * k * k, pixels = out.rows * out.cols;
  Matrix patches = Matrix::Zero(q_count, x.rows() * pixels);
  for (Eigen::Index b = 0; b < x.rows(); ++b)
    for (int c = 0; c < cs.in.channels; ++c)
      for (int i = 0; i < k; ++i)
        for (int j = 0; j < k; ++j)
          for (int oy = 0; oy < out.rows; ++oy)
            for (int ox = 0; ox < out.cols; ++ox) {
              const int yy = oy * cs.stride - cs.padding + i, xx = ox * cs.stride - cs.padding + j;
              if (yy < 0 || yy >= cs.in.rows || xx < 0 || xx >= cs.in.cols) continue;
              patches((c * k + i) * k + j, b * pixels + oy * out.cols + ox) =
                  x(b, (c * cs.in.rows + yy) * cs.in.cols + xx);
            }
  return patches;
}

TEST(Conv2dLayer, TheWorkingCopyChangesNeitherTheForwardsSumsNorTheGradients) {
  const std::vector<ConvCase> cases = {
      {{4, 21, 21}, 16, 3, 1, 1},  {{16, 21, 21}, 32, 3, 2, 0}, {{32, 10, 10}, 32, 3, 2, 0},  // fast
      {{16, 11, 11}, 32, 3, 2, 0},                                                           // small
      {{2, 100, 172}, 32, 8, 4, 0},                                                          // paper conv1
      {{3, 8, 7}, 5, 4, 3, 2},     {{4, 2, 2}, 3, 3, 2, 0},     {{2, 5, 6}, 2, 3, 1, 2},     {{1, 9, 9}, 2, 4, 2, 0}};
  const gemm::Kernel original = gemm::current();
  for (gemm::Kernel kernel : {gemm::Kernel::kPortable, gemm::Kernel::kAvx2, gemm::Kernel::kAvx512}) {
    if (!gemm::use(kernel)) continue;
    for (const ConvCase& cs : cases) {
      SCOPED_TRACE(testing::Message() << gemm::name(kernel) << ": " << cs.in.channels << "x" << cs.in.rows << "x"
                                      << cs.in.cols << " kernel " << cs.kernel << " stride " << cs.stride << " padding "
                                      << cs.padding);
      base::Rng rng(31);
      Conv2d conv(cs.in, cs.out_channels, cs.kernel, cs.stride, cs.padding, rng);
      const Shape out = conv.output_shape();
      Param& w = *conv.params()[0];
      Param& bias = *conv.params()[1];
      for (int o = 0; o < cs.out_channels; ++o) bias.value(0, o) = 0.1f * static_cast<float>(o % 5) - 0.2f;
      const int batch = 3, pixels = out.rows * out.cols, q_count = static_cast<int>(w.value.cols());
      const Matrix x = random_matrix(batch, cs.in.size(), rng);
      const Matrix y = conv.forward(x);

      // Forward: bias + W * patches, on the same product over strided tables.
      const Matrix patches = explicit_patches(cs, out, x);
      Matrix expected(cs.out_channels, batch * pixels);
      for (int o = 0; o < cs.out_channels; ++o) expected.row(o).setConstant(bias.value(0, o));
      const auto w_rows = gemm::strided(cs.out_channels, q_count), depth = gemm::strided(q_count, 1);
      const auto p_rows = gemm::strided(batch * pixels, 1), p_depth = gemm::strided(q_count, batch * pixels);
      const auto c_rows = gemm::strided(cs.out_channels, batch * pixels), c_cols = gemm::strided(batch * pixels, 1);
      gemm::multiply(cs.out_channels, batch * pixels, q_count, {w.value.data(), w_rows.data(), depth.data()},
                     {patches.data(), p_rows.data(), p_depth.data()}, {expected.data(), c_rows.data(), c_cols.data()},
                     true);
      int differ = 0;
      for (int b = 0; b < batch; ++b)
        for (int o = 0; o < cs.out_channels; ++o)
          for (int p = 0; p < pixels; ++p) differ += y(b, o * pixels + p) != expected(o, b * pixels + p);
      EXPECT_EQ(differ, 0) << "of " << batch * cs.out_channels * pixels << " outputs";

      // Gradients: dW(o, q) = sum dy(o, (b, p)) patches(q, (b, p)); db(o) = sum dy; dx by
      // scattering W^T dy back over the kernel's reach, all in double.
      const Matrix dy = random_matrix(batch, out.size(), rng);
      for (Param* p : conv.params()) p->grad.setZero();
      const Matrix dx = conv.backward(dy);
      double worst_w = 0, worst_b = 0, worst_x = 0, scale_w = 0, scale_x = 0;
      for (int o = 0; o < cs.out_channels; ++o) {
        double db = 0;
        for (int b = 0; b < batch; ++b)
          for (int p = 0; p < pixels; ++p) db += dy(b, o * pixels + p);
        worst_b = std::max(worst_b, std::fabs(db - bias.grad(0, o)));
        for (int q = 0; q < q_count; ++q) {
          double dw = 0;
          for (int b = 0; b < batch; ++b)
            for (int p = 0; p < pixels; ++p) dw += static_cast<double>(dy(b, o * pixels + p)) * patches(q, b * pixels + p);
          worst_w = std::max(worst_w, std::fabs(dw - w.grad(o, q)));
          scale_w = std::max(scale_w, std::fabs(dw));
        }
      }
      std::vector<double> dx_expected(static_cast<std::size_t>(batch * cs.in.size()), 0.0);
      const int k = cs.kernel;
      for (int b = 0; b < batch; ++b)
        for (int o = 0; o < cs.out_channels; ++o)
          for (int oy = 0; oy < out.rows; ++oy)
            for (int ox = 0; ox < out.cols; ++ox)
              for (int c = 0; c < cs.in.channels; ++c)
                for (int i = 0; i < k; ++i)
                  for (int j = 0; j < k; ++j) {
                    const int yy = oy * cs.stride - cs.padding + i, xx = ox * cs.stride - cs.padding + j;
                    if (yy < 0 || yy >= cs.in.rows || xx < 0 || xx >= cs.in.cols) continue;
                    dx_expected[static_cast<std::size_t>(b * cs.in.size() + (c * cs.in.rows + yy) * cs.in.cols + xx)] +=
                        static_cast<double>(w.value(o, (c * k + i) * k + j)) * dy(b, (o * out.rows + oy) * out.cols + ox);
                  }
      for (int b = 0; b < batch; ++b)
        for (int i = 0; i < cs.in.size(); ++i) {
          const double e = dx_expected[static_cast<std::size_t>(b * cs.in.size() + i)];
          worst_x = std::max(worst_x, std::fabs(e - dx(b, i)));
          scale_x = std::max(scale_x, std::fabs(e));
        }
      EXPECT_GT(scale_w, 0.0);
      EXPECT_GT(scale_x, 0.0);
      EXPECT_LE(worst_w, 1e-4 * std::max(1.0, scale_w));
      EXPECT_LE(worst_b, 1e-3);
      EXPECT_LE(worst_x, 1e-4 * std::max(1.0, scale_x));
    }
  }
  gemm::use(original);
}

// A layer keeps its working copies and tables between calls (one for single states, one for
// batches): whatever ran before, a forward and backward give what a fresh layer gives.
TEST(Conv2dLayer, ForwardsOfOtherBatchesInBetweenChangeNothing) {
  for (const ConvCase cs : {ConvCase{{4, 21, 21}, 16, 3, 1, 1}, ConvCase{{16, 21, 21}, 32, 3, 2, 0},
                            ConvCase{{3, 8, 7}, 5, 4, 3, 2}}) {
    base::Rng init(8), data(9);
    Conv2d fresh(cs.in, cs.out_channels, cs.kernel, cs.stride, cs.padding, init);
    base::Rng init_again(8);
    Conv2d used(cs.in, cs.out_channels, cs.kernel, cs.stride, cs.padding, init_again);
    const Matrix x = random_matrix(4, cs.in.size(), data, 2.0f);
    const Matrix dy = random_matrix(4, fresh.output_shape().size(), data);
    const Matrix y = fresh.forward(x);
    for (Param* p : fresh.params()) p->grad.setZero();
    const Matrix dx = fresh.backward(dy);
    // Larger values everywhere, then a single state, then a bigger batch, then the batch again.
    used.forward(random_matrix(4, cs.in.size(), data, 50.0f));
    used.backward(random_matrix(4, fresh.output_shape().size(), data, 50.0f));
    used.forward(random_matrix(1, cs.in.size(), data, 50.0f));
    used.forward(random_matrix(7, cs.in.size(), data, 50.0f));
    used.backward(random_matrix(7, fresh.output_shape().size(), data, 50.0f));
    EXPECT_EQ(used.forward(x), y);
    for (Param* p : used.params()) p->grad.setZero();
    EXPECT_EQ(used.backward(dy), dx);
    for (std::size_t i = 0; i < 2; ++i) EXPECT_EQ(used.params()[i]->grad, fresh.params()[i]->grad);
    // A single state between a forward and its backward is an error only for the backward of
    // the batch (the layer keeps the last forward's input), so the learner's order must be kept.
    used.forward(x);
    used.forward(x.topRows(1));
    EXPECT_THROW(used.backward(dy), std::invalid_argument);
  }
}

TEST(Conv2dLayer, GradientsMatchFiniteDifferences) {
  base::Rng rng(3);
  Conv2d conv({2, 7, 6}, 3, 3, 2, 1, rng);
  check_gradients(conv, random_matrix(2, 2 * 7 * 6, rng), rng);
  Conv2d strided({1, 9, 9}, 2, 4, 2, 0, rng);
  check_gradients(strided, random_matrix(3, 81, rng), rng);
  Conv2d same({2, 5, 6}, 2, 3, 1, 2, rng);  // stride 1, padding wider than the kernel's reach
  check_gradients(same, random_matrix(2, 60, rng), rng);
  Conv2d overhang({4, 2, 2}, 3, 3, 2, 0, rng);  // a 3 x 3 kernel on a 2 x 2 input (the fast net on a 5 x 5 window)
  check_gradients(overhang, random_matrix(3, 16, rng), rng);
}

TEST(LinearLayer, ForwardIsXWtPlusBAndGradientsMatch) {
  base::Rng rng(4);
  Linear lin(5, 3, rng);
  Param& w = *lin.params()[0];
  Param& b = *lin.params()[1];
  b.value << 0.5f, -1.0f, 2.0f;
  const Matrix x = random_matrix(4, 5, rng);
  const Matrix y = lin.forward(x);
  for (int n = 0; n < 4; ++n)
    for (int o = 0; o < 3; ++o) {
      double sum = b.value(0, o);
      for (int i = 0; i < 5; ++i) sum += w.value(o, i) * x(n, i);
      EXPECT_NEAR(y(n, o), sum, 1e-5);
    }
  check_gradients(lin, random_matrix(4, 5, rng), rng);
}

TEST(ReluLayer, ZeroesNegativesAndPassesGradientOnlyWherePositive) {
  ReLU relu({1, 1, 4});
  Matrix x(1, 4);
  x << -2.0f, -0.5f, 0.5f, 3.0f;
  EXPECT_EQ(relu.forward(x), (Matrix(1, 4) << 0.0f, 0.0f, 0.5f, 3.0f).finished());
  Matrix g(1, 4);
  g << 1.0f, 2.0f, 3.0f, 4.0f;
  EXPECT_EQ(relu.backward(g), (Matrix(1, 4) << 0.0f, 0.0f, 3.0f, 4.0f).finished());
  base::Rng rng(5);
  Matrix away = random_matrix(3, 10, rng);
  for (Eigen::Index i = 0; i < away.size(); ++i) away.data()[i] += away.data()[i] > 0 ? 0.2f : -0.2f;  // off the kink
  ReLU wide({1, 1, 10});
  check_gradients(wide, away, rng);
}

TEST(FlattenLayer, KeepsValuesAndReportsAFlatShape) {
  Flatten f({3, 4, 5});
  EXPECT_EQ(f.output_shape(), (Shape{60, 1, 1}));
  base::Rng rng(6);
  const Matrix x = random_matrix(2, 60, rng);
  EXPECT_EQ(f.forward(x), x);
  EXPECT_EQ(f.backward(x), x);
}

// The chain rule through a stack of convolutions, a flatten and linear layers. ReLUs are left out
// here on purpose: finite differences across a ReLU kink are wrong by construction (seen with one
// seed in six), and ReLU has its own check above, away from the kink.
TEST(LayerGradients, BackwardParamsGivesBackwardsParameterGradientsExactly) {
  base::Rng rng(21);
  Conv2d conv({3, 9, 11}, 5, 3, 2, 1, rng);
  Linear lin(17, 6, rng);
  for (Layer* layer : std::initializer_list<Layer*>{&conv, &lin}) {
    const int in = layer == &conv ? 3 * 9 * 11 : 17;
    const Matrix x = random_matrix(4, in, rng);
    const Matrix dy = random_matrix(4, layer->output_shape().size(), rng);
    for (Param* p : layer->params()) p->grad.setZero();
    layer->forward(x);
    layer->backward(dy);
    std::vector<Matrix> full;
    for (Param* p : layer->params()) full.push_back(p->grad);
    for (Param* p : layer->params()) p->grad.setZero();
    layer->backward_params(dy);
    const auto params = layer->params();
    for (std::size_t i = 0; i < params.size(); ++i) EXPECT_EQ(params[i]->grad, full[i]) << layer->describe();
    EXPECT_GT(full[0].norm(), 0.0f);
  }
}

TEST(NetworkGradients, TheChainRuleThroughAConvAndLinearStackMatchesFiniteDifferences) {
  for (std::uint64_t seed : {7, 8, 13}) {
    base::Rng rng(seed);
    Network net({2, 12, 14});
    net.conv(4, 4, 2, 0, rng).conv(4, 3, 1, 1, rng).flatten().linear(6, rng).linear(8, rng);
    EXPECT_EQ(net.output_shape(), (Shape{8, 1, 1}));
    const Matrix x = random_matrix(2, 2 * 12 * 14, rng);
    const Matrix r = random_matrix(2, 8, rng);
    net.zero_grad();
    net.forward(x);
    net.backward(r);
    const float h = 1e-3f;
    for (Param* p : net.params()) {
      const Matrix grad = p->grad;
      for (Eigen::Index i = 0; i < p->value.size(); i += std::max<Eigen::Index>(1, p->value.size() / 10)) {
        const float keep = p->value.data()[i];
        p->value.data()[i] = keep + h;
        const double up = net.forward(x).cwiseProduct(r).sum();
        p->value.data()[i] = keep - h;
        const double down = net.forward(x).cwiseProduct(r).sum();
        p->value.data()[i] = keep;
        const double numeric = (up - down) / (2 * h);
        EXPECT_NEAR(grad.data()[i], numeric, 3e-2 * std::max({1.0, std::fabs(numeric)}))
            << "seed " << seed << " " << p->name << "[" << i << "]";
      }
    }
  }
}

TEST(Initialisation, HeNormalAndTheSameSeedGivesTheSameNetwork) {
  base::Rng a(11), b(11), c(12);
  Linear la(1000, 200, a), lb(1000, 200, b), lc(1000, 200, c);
  EXPECT_EQ(la.params()[0]->value, lb.params()[0]->value);
  EXPECT_NE(la.params()[0]->value, lc.params()[0]->value);
  // 200 000 draws of N(0, 2/1000): the sample deviation within 1% of sqrt(0.002).
  const Matrix& w = la.params()[0]->value;
  const double mean = w.mean();
  const double sd = std::sqrt((w.array() - static_cast<float>(mean)).square().mean());
  EXPECT_NEAR(mean, 0.0, 5e-4);
  EXPECT_NEAR(sd, std::sqrt(0.002), 0.01 * std::sqrt(0.002));
  EXPECT_TRUE(la.params()[1]->value.isZero());
}

TEST(Losses, MseAndHuberByHand) {
  Matrix p(1, 4), t(1, 4);
  p << 0.0f, 1.0f, 3.0f, -2.0f;
  t << 0.0f, 0.5f, 0.0f, 0.0f;  // errors 0, 0.5, 3, -2
  const Loss m = mse(p, t);
  EXPECT_NEAR(m.value, (0 + 0.25 + 9 + 4) / 4.0, 1e-6);
  EXPECT_EQ(m.grad, (Matrix(1, 4) << 0.0f, 0.25f, 1.5f, -1.0f).finished());  // 2 e / n
  const Loss h = huber(p, t, 1.0);
  // 0.5 * 0.25 = 0.125; |3| -> 3 - 0.5 = 2.5; |-2| -> 2 - 0.5 = 1.5
  EXPECT_NEAR(h.value, (0 + 0.125 + 2.5 + 1.5) / 4.0, 1e-6);
  EXPECT_EQ(h.grad, (Matrix(1, 4) << 0.0f, 0.125f, 0.25f, -0.25f).finished());  // clip(e, -1, 1) / n
}

TEST(DuelingCombination, IsValuePlusAdvantageLessItsMeanByHand) {
  Matrix value(2, 1), advantage(2, 4);
  value << 2.0f, -1.0f;
  advantage << 1.0f, 2.0f, 3.0f, 6.0f,  // mean 3
               0.0f, 0.0f, 0.0f, 4.0f;  // mean 1
  EXPECT_EQ(dueling_combine(value, advantage), (Matrix(2, 4) << 0.0f, 1.0f, 2.0f, 5.0f, -2.0f, -2.0f, -2.0f, 2.0f).finished());
  // A gradient on Q(s, a0) alone: V gets all of it, A_a0 three quarters, the other three -1/4 each.
  Matrix dq(2, 4), dv, da;
  dq << 1.0f, 0.0f, 0.0f, 0.0f,
        1.0f, 2.0f, 3.0f, 2.0f;  // sum 8, mean 2
  dueling_gradients(dq, dv, da);
  EXPECT_EQ(dv, (Matrix(2, 1) << 1.0f, 8.0f).finished());
  EXPECT_EQ(da, (Matrix(2, 4) << 0.75f, -0.25f, -0.25f, -0.25f, -1.0f, 0.0f, 1.0f, 0.0f).finished());
  EXPECT_THROW(dueling_combine(Matrix(3, 1), advantage), std::invalid_argument);
}

TEST(DuelingHead, GradientsMatchFiniteDifferencesAndTheMeanAdvantageIsZero) {
  base::Rng rng(31);
  DuelingHead head(10, 6, 8, rng);
  EXPECT_EQ(head.output_shape(), (Shape{8, 1, 1}));
  EXPECT_EQ(head.params().size(), 8u);  // two Linear layers per stream, weight and bias each
  const Matrix x = random_matrix(3, 10, rng);
  check_gradients(head, x, rng);
  // Q - mean_a Q is A - mean A, and mean_a Q is V: so the head's Q shifted by its row mean sums to
  // zero, and backward_params gives backward's parameter gradients.
  const Matrix q = head.forward(x);
  for (Eigen::Index i = 0; i < q.rows(); ++i) EXPECT_NEAR((q.row(i).array() - q.row(i).mean()).sum(), 0.0f, 1e-5);
  const Matrix dy = random_matrix(3, 8, rng);
  for (Param* p : head.params()) p->grad.setZero();
  head.forward(x);
  head.backward(dy);
  std::vector<Matrix> full;
  for (Param* p : head.params()) full.push_back(p->grad);
  for (Param* p : head.params()) p->grad.setZero();
  head.backward_params(dy);
  const auto params = head.params();
  for (std::size_t i = 0; i < params.size(); ++i) EXPECT_EQ(params[i]->grad, full[i]) << i;
}

TEST(Losses, WeightedHuberScalesEachTermByHand) {
  Matrix p(1, 3), t(1, 3), w(1, 3);
  p << 0.5f, 3.0f, -2.0f;
  t << 0.0f, 0.0f, 0.0f;  // errors 0.5, 3, -2: Huber terms 0.125, 2.5, 1.5
  w << 1.0f, 0.5f, 0.25f;
  const Loss l = weighted_huber(p, t, w, 1.0);
  EXPECT_NEAR(l.value, (0.125 + 0.5 * 2.5 + 0.25 * 1.5) / 3.0, 1e-6);
  // clip(e, -1, 1) / n, times the weight
  EXPECT_EQ(l.grad, (Matrix(1, 3) << 0.5f / 3.0f, 0.5f / 3.0f, -0.25f / 3.0f).finished());
  EXPECT_THROW(weighted_huber(p, t, Matrix(3, 1), 1.0), std::invalid_argument);
}

TEST(AdamOptimiser, MatchesTheUpdateRuleComputedByHand) {
  Param p{Matrix::Constant(1, 2, 1.0f), Matrix::Zero(1, 2), "p"};
  Adam adam({&p}, AdamConfig{0.1, 0.9, 0.999, 1e-8});
  // Step 1 with g = (0.5, -2): m_hat = g, v_hat = g^2, so each value moves by lr * g / |g| = 0.1.
  p.grad << 0.5f, -2.0f;
  adam.step();
  EXPECT_NEAR(p.value(0, 0), 0.9, 1e-6);
  EXPECT_NEAR(p.value(0, 1), 1.1, 1e-6);
  EXPECT_TRUE(p.stale);  // consumed: the next backward writes it
  // Step 2 with g = (1, 1), computed here in double from the textbook formulas.
  p.grad << 1.0f, 1.0f;
  p.stale = false;  // as a backward leaves it
  adam.step();
  const double g1[2] = {0.5, -2.0};
  for (int i = 0; i < 2; ++i) {
    const double m = 0.9 * (0.1 * g1[i]) + 0.1 * 1.0, v = 0.999 * (0.001 * g1[i] * g1[i]) + 0.001 * 1.0;
    const double m_hat = m / (1 - 0.81), v_hat = v / (1 - 0.999 * 0.999);
    const double expected = (i == 0 ? 0.9 : 1.1) - 0.1 * m_hat / (std::sqrt(v_hat) + 1e-8);
    EXPECT_NEAR(p.value(0, i), expected, 1e-5) << i;
  }
  EXPECT_EQ(adam.steps(), 2);
}

TEST(AdamOptimiser, AStepWithoutABackwardSinceTheLastIsAZeroGradientStep) {
  Param p{Matrix::Constant(1, 1, 1.0f), Matrix::Zero(1, 1), "p"};
  Adam adam({&p}, AdamConfig{0.1, 0.9, 0.999, 1e-8});
  p.grad << 2.0f;
  adam.step();  // m = 0.2, v = 0.004; the value moves to 0.9
  p.grad << 100.0f;  // written by hand after the step, without a backward: not a gradient
  adam.step();
  const double m = 0.9 * 0.2, v = 0.999 * 0.004;
  const double expected = 0.9 - 0.1 * (m / (1 - 0.81)) / (std::sqrt(v / (1 - 0.999 * 0.999)) + 1e-8);
  EXPECT_NEAR(p.value(0, 0), expected, 1e-5);
}

TEST(AdamOptimiser, TheBackwardAfterAStepWritesTheGradientInsteadOfAddingToIt) {
  base::Rng rng(31);
  Linear lin(5, 3, rng);
  Conv2d conv({1, 4, 4}, 2, 3, 1, 0, rng);
  for (Layer* layer : std::initializer_list<Layer*>{&lin, &conv}) {
    const int in = layer == &lin ? 5 : 16;
    const Matrix x = random_matrix(2, in, rng);
    const Matrix dy = random_matrix(2, layer->output_shape().size(), rng);
    Adam adam(layer->params(), AdamConfig{});
    for (Param* p : layer->params()) p->grad.setZero();
    layer->forward(x);
    layer->backward(dy);
    adam.step();
    // The gradient at the new weights, from zeroed gradients on a copy of them.
    std::vector<Matrix> weights;
    for (Param* p : layer->params()) weights.push_back(p->value);
    layer->forward(x);
    layer->backward(dy);
    std::vector<Matrix> after_step;
    for (Param* p : layer->params()) after_step.push_back(p->grad);
    for (Param* p : layer->params()) {
      p->grad.setZero();
      p->stale = false;
    }
    layer->forward(x);
    layer->backward(dy);
    const auto params = layer->params();
    for (std::size_t i = 0; i < params.size(); ++i) {
      EXPECT_EQ(params[i]->value, weights[i]);
      EXPECT_EQ(after_step[i], params[i]->grad) << layer->describe() << " " << params[i]->name;
    }
  }
}

TEST(Training, AdamAndHuberFitASmallRegression) {
  // y = (sum of the inputs, their difference): a 2-layer net gets the loss 10x down.
  base::Rng rng(21);
  Network net({4, 1, 1});
  net.linear(16, rng).relu().linear(2, rng);
  Adam adam(net.params(), AdamConfig{1e-2});
  auto batch = [&](Matrix& x, Matrix& y) {
    x = random_matrix(32, 4, rng);
    y.resize(32, 2);
    y.col(0) = x.rowwise().sum();
    y.col(1) = x.col(0) - x.col(1);
  };
  Matrix x, y;
  batch(x, y);
  const double first = huber(net.forward(x), y).value;
  for (int i = 0; i < 400; ++i) {
    batch(x, y);
    const Loss l = huber(net.forward(x), y);
    net.backward(l.grad);
    adam.step();
  }
  batch(x, y);
  EXPECT_LT(huber(net.forward(x), y).value, first / 10);
}

TEST(HalfInference, ASingleStateThroughHalfWeightsStaysCloseAndFollowsEveryWeightChange) {
  base::Rng rng(51);
  Linear lin(1000, 37, rng);
  if (!lin.set_half_inference(true)) GTEST_SKIP() << "no F16C/AVX2 on this CPU";
  ASSERT_TRUE(lin.set_half_inference(false));
  const Matrix x = random_matrix(1, 1000, rng);
  const Matrix exact = lin.forward(x);
  ASSERT_TRUE(lin.set_half_inference(true));
  auto close_to_float = [&](const Matrix& half, const Matrix& full) {
    // Half precision keeps 11 significant bits: each weight within 2^-11 of itself, so the sum
    // is within 2^-11 * sum |w x| (plus float rounding).
    const Matrix scale = x.cwiseAbs() * lin.params()[0]->value.cwiseAbs().transpose();
    for (int o = 0; o < 37; ++o) EXPECT_NEAR(half(0, o), full(0, o), 1e-3f * scale(0, o) + 1e-6f) << o;
  };
  // Both matrix-vector products (AVX2 eight lanes, AVX-512 sixteen), 37 rows: 9 blocks of four
  // and a single row, 1000 columns: a tail after the last full vector.
  const gemm::Kernel saved = gemm::current();
  for (const gemm::Kernel k : {gemm::Kernel::kAvx2, gemm::Kernel::kAvx512}) {
    if (!gemm::use(k)) continue;
    SCOPED_TRACE(gemm::name(k));
    const Matrix half = lin.forward(x);
    EXPECT_NE(half, exact);  // it is the half path
    close_to_float(half, exact);
  }
  gemm::use(saved);
  // An optimiser step changes the weights: the next single state must see them.
  Adam adam(lin.params(), AdamConfig{0.05});
  const Matrix batch = random_matrix(4, 1000, rng);  // Linear keeps a reference to it for backward
  lin.forward(batch);  // batches stay in float
  lin.backward(random_matrix(4, 37, rng));
  adam.step();
  const Matrix after = lin.forward(x);
  ASSERT_TRUE(lin.set_half_inference(false));
  const Matrix exact_after = lin.forward(x);
  EXPECT_GT((exact_after - exact).cwiseAbs().maxCoeff(), 0.01f);
  close_to_float(after, exact_after);
  // So must a target sync (copy_parameters_from) into a network that acts in half precision.
  Network a({1, 1, 1000}), b({1, 1, 1000});
  base::Rng ra(1), rb(2);
  a.flatten().linear(37, ra);
  b.flatten().linear(37, rb);
  EXPECT_EQ(a.set_half_inference(true, 1000), 1);
  const Matrix before_sync = a.forward(x);
  a.copy_parameters_from(b);
  const Matrix synced = a.forward(x), reference = b.forward(x);
  EXPECT_GT((synced - before_sync).cwiseAbs().maxCoeff(), 0.01f);
  for (int o = 0; o < 37; ++o) EXPECT_NEAR(synced(0, o), reference(0, o), 0.01f);
  EXPECT_EQ(a.set_half_inference(true, 1'000'000), 0);  // no layer that large
}

TEST(TargetSync, CopyParametersMakesTheNetworksAgree) {
  base::Rng a(1), b(2);
  Network main_net({3, 1, 1}), target({3, 1, 1});
  main_net.linear(5, a).relu().linear(2, a);
  target.linear(5, b).relu().linear(2, b);
  const Matrix x = random_matrix(4, 3, a);
  EXPECT_NE(main_net.forward(x), target.forward(x));
  target.copy_parameters_from(main_net);
  EXPECT_EQ(main_net.forward(x), target.forward(x));
  Network other({3, 1, 1});
  other.linear(6, a);
  EXPECT_THROW(other.copy_parameters_from(main_net), std::invalid_argument);
}

}  // namespace
}  // namespace railsan::nn
