// The blocked matrix product of nn/gemm.h against a plain triple loop in double, for every
// micro-kernel this CPU runs: sizes on and off the tile and block edges, operands scattered in
// memory through their offset tables, and a col2im-like target where several products add into
// one address.
#include <algorithm>
#include <cmath>
#include <numeric>

#include <gtest/gtest.h>

#include "nn/gemm.h"
#include "base/rng.h"

namespace railsan::nn::gemm {
namespace {

struct KernelGuard {
  Kernel saved = current();
  ~KernelGuard() { use(saved); }
};

std::vector<Kernel> kernels() {
  std::vector<Kernel> out;
  for (Kernel k : {Kernel::kPortable, Kernel::kAvx2, Kernel::kAvx512})
    if (supported(k)) out.push_back(k);
  return out;
}

// An operand of `outer` x `depth` elements, stored at shuffled places of a larger buffer.
struct Scattered {
  std::vector<float> data;
  std::vector<Offset> outer, depth;
  float at(int o, int d) const { return data[static_cast<std::size_t>(outer[o] + depth[d])]; }
  Operand operand() const { return {data.data(), outer.data(), depth.data()}; }
};

enum class Layout { kRowMajor, kColumnMajor, kScattered };

// (outer, depth) row-major (depth contiguous), column-major (outer contiguous), or rows and
// columns placed in a random order with gaps, so that neither direction is contiguous.
Scattered make_operand(int outer, int depth, Layout layout, base::Rng& rng) {
  Scattered s;
  std::vector<Offset> rows(static_cast<std::size_t>(outer)), cols(static_cast<std::size_t>(depth));
  std::iota(rows.begin(), rows.end(), 0);
  std::iota(cols.begin(), cols.end(), 0);
  Offset row_step = depth, col_step = 1;
  if (layout == Layout::kColumnMajor) row_step = 1, col_step = outer;
  if (layout == Layout::kScattered) {
    for (std::size_t i = rows.size(); i > 1; --i) std::swap(rows[i - 1], rows[rng.below(i)]);
    for (std::size_t i = cols.size(); i > 1; --i) std::swap(cols[i - 1], cols[rng.below(i)]);
    row_step = 4 * depth + 3, col_step = 2;
  }
  for (Offset r : rows) s.outer.push_back(r * row_step);
  for (Offset c : cols) s.depth.push_back(c * col_step);
  s.data.resize(static_cast<std::size_t>((outer - 1) * row_step + (depth - 1) * col_step + 1));
  for (float& v : s.data) v = static_cast<float>(rng.uniform01() * 2.0 - 1.0);
  return s;
}

TEST(MatrixProduct, EveryKernelMatchesATripleLoopOnAndOffTheBlockEdges) {
  KernelGuard guard;
  struct Size {
    int m, n, d;
  };
  const Size sizes[] = {{1, 1, 1}, {7, 5, 3}, {8, 32, 16}, {13, 45, 300}, {33, 70, 9}, {130, 17, 600}, {9, 1100, 40}};
  for (Kernel k : kernels()) {
    ASSERT_TRUE(use(k));
    for (const Size sz : sizes) {
      for (const int layouts : {0, 1, 2, 3, 4, 5, 6, 7, 8}) {
        for (const bool accumulate : {false, true}) {
          SCOPED_TRACE(testing::Message() << name(k) << " " << sz.m << "x" << sz.n << "x" << sz.d << " layouts "
                                          << layouts << (accumulate ? " +=" : " ="));
          base::Rng rng(static_cast<std::uint64_t>(sz.m * 1000 + sz.n * 10 + sz.d));
          const Scattered a = make_operand(sz.m, sz.d, static_cast<Layout>(layouts / 3), rng);
          const Scattered b = make_operand(sz.n, sz.d, static_cast<Layout>(layouts % 3), rng);
          std::vector<float> c(static_cast<std::size_t>(sz.m) * sz.n);
          for (float& v : c) v = static_cast<float>(rng.uniform01());
          const std::vector<float> before = c;
          const auto rows = strided(sz.m, sz.n), cols = strided(sz.n, 1);
          multiply(sz.m, sz.n, sz.d, a.operand(), b.operand(), {c.data(), rows.data(), cols.data()}, accumulate);
          for (int m = 0; m < sz.m; ++m) {
            for (int n = 0; n < sz.n; ++n) {
              double sum = accumulate ? before[static_cast<std::size_t>(m * sz.n + n)] : 0.0;
              for (int d = 0; d < sz.d; ++d) sum += static_cast<double>(a.at(m, d)) * b.at(n, d);
              ASSERT_NEAR(c[static_cast<std::size_t>(m * sz.n + n)], sum, 1e-4 * (1.0 + std::abs(sum))) << m << "," << n;
            }
          }
        }
      }
    }
  }
}

TEST(MatrixProduct, ProductsThatShareAnAddressAllAddIntoIt) {
  // C(m, n) at address m + n: a scatter-add like col2im's, where many (m, n) meet. The columns
  // of one row stay distinct (as col2im's do); rows collide.
  KernelGuard guard;
  const int M = 20, N = 23, D = 37;
  base::Rng rng(5);
  const Scattered a = make_operand(M, D, Layout::kRowMajor, rng), b = make_operand(N, D, Layout::kScattered, rng);
  std::vector<Offset> rows(M), cols(N);
  for (int m = 0; m < M; ++m) rows[m] = m;
  for (int n = 0; n < N; ++n) cols[n] = n;
  std::vector<double> expected(2 * N, 0.0);
  for (int m = 0; m < M; ++m)
    for (int n = 0; n < N; ++n)
      for (int d = 0; d < D; ++d) expected[static_cast<std::size_t>(m + n)] += static_cast<double>(a.at(m, d)) * b.at(n, d);
  for (Kernel k : kernels()) {
    ASSERT_TRUE(use(k));
    std::vector<float> c(2 * N, 0.0f);
    multiply(M, N, D, a.operand(), b.operand(), {c.data(), rows.data(), cols.data()}, true);
    for (std::size_t i = 0; i < c.size(); ++i) EXPECT_NEAR(c[i], expected[i], 1e-3) << name(k) << " address " << i;
  }
}

// B's columns side by side in runs with gaps between them (a convolution's images in a batch):
// the full panels inside a run are read in place, the panels across a gap and the last partial
// one are packed, in one block of the product.
TEST(MatrixProduct, PanelsReadInPlaceAndPackedPanelsMixInOneBlock) {
  KernelGuard guard;
  for (Kernel k : kernels()) {
    ASSERT_TRUE(use(k));
    for (const int run : {45, 64, 100, 483}) {
      SCOPED_TRACE(testing::Message() << name(k) << " runs of " << run);
      const int M = 13, N = 3 * run + 7, D = 37;
      base::Rng rng(static_cast<std::uint64_t>(run));
      const Scattered a = make_operand(M, D, Layout::kRowMajor, rng);
      Scattered b;
      for (int n = 0; n < N; ++n) b.outer.push_back((n / run) * (run + 11) + n % run);  // a gap of 11 after each run
      const Offset width = (N / run + 1) * (run + 11);
      for (int d = 0; d < D; ++d) b.depth.push_back(d * width);
      b.data.resize(static_cast<std::size_t>(D * width));
      for (float& v : b.data) v = static_cast<float>(rng.uniform01() * 2.0 - 1.0);
      std::vector<float> c(static_cast<std::size_t>(M) * N, 0.0f);
      const auto rows = strided(M, N), cols = strided(N, 1);
      multiply(M, N, D, a.operand(), b.operand(), {c.data(), rows.data(), cols.data()}, false);
      for (int m = 0; m < M; ++m)
        for (int n = 0; n < N; ++n) {
          double sum = 0.0;
          for (int d = 0; d < D; ++d) sum += static_cast<double>(a.at(m, d)) * b.at(n, d);
          ASSERT_NEAR(c[static_cast<std::size_t>(m * N + n)], sum, 1e-4 * (1.0 + std::abs(sum))) << m << "," << n;
        }
    }
  }
}

// multiply_runs: the depth in R runs of L consecutive floats in each operand, at scattered
// starts; M and N on and off its 4 x 4 blocks, L on and off the vector width (tails), runs
// grouped for L2 or not (a long L), written or added, against a loop in double.
TEST(MatrixProduct, ProductsOverRunsMatchALoopOnEveryKernel) {
  KernelGuard guard;
  struct Size {
    int m, n, runs, length;
  };
  const Size sizes[] = {{1, 1, 1, 1}, {4, 4, 3, 16}, {5, 7, 2, 17}, {16, 36, 5, 483}, {9, 3, 4, 7}, {3, 13, 2, 70000}};
  for (Kernel k : kernels()) {
    ASSERT_TRUE(use(k));
    for (const Size sz : sizes) {
      for (const bool accumulate : {false, true}) {
        SCOPED_TRACE(testing::Message() << name(k) << " " << sz.m << "x" << sz.n << " runs " << sz.runs << " of "
                                        << sz.length << (accumulate ? " +=" : " ="));
        base::Rng rng(static_cast<std::uint64_t>(sz.m * 100 + sz.n * 10 + sz.length));
        // Row o of an operand at o * (length + 3); run s at s * rows * (length + 3) + 5 * s.
        auto make = [&](int rows, std::vector<Offset>& outer, std::vector<Offset>& start) {
          for (int o = 0; o < rows; ++o) outer.push_back(static_cast<Offset>(o) * (sz.length + 3));
          for (int r = 0; r < sz.runs; ++r) start.push_back(static_cast<Offset>(r) * rows * (sz.length + 3) + 5 * r);
          std::vector<float> data(static_cast<std::size_t>(sz.runs) * rows * (sz.length + 3) + 5 * sz.runs + 1);
          for (float& v : data) v = static_cast<float>(rng.uniform01() * 2.0 - 1.0);
          return data;
        };
        std::vector<Offset> a_outer, a_start, b_outer, b_start;
        const std::vector<float> a = make(sz.m, a_outer, a_start), b = make(sz.n, b_outer, b_start);
        // C(m, n) at m * (n + 2) + n: rows with a gap.
        const auto rows = strided(sz.m, sz.n + 2), cols = strided(sz.n, 1);
        std::vector<float> c(static_cast<std::size_t>(sz.m) * (sz.n + 2));
        for (float& v : c) v = static_cast<float>(rng.uniform01());
        const std::vector<float> before = c;
        multiply_runs(sz.m, sz.n, sz.runs, sz.length, {a.data(), a_outer.data(), a_start.data()},
                      {b.data(), b_outer.data(), b_start.data()}, {c.data(), rows.data(), cols.data()}, accumulate);
        for (int m = 0; m < sz.m; ++m)
          for (int n = 0; n < sz.n; ++n) {
            const std::size_t at = static_cast<std::size_t>(rows[m] + cols[n]);
            double sum = accumulate ? before[at] : 0.0;
            for (int r = 0; r < sz.runs; ++r)
              for (int d = 0; d < sz.length; ++d)
                sum += static_cast<double>(a[static_cast<std::size_t>(a_outer[m] + a_start[r] + d)]) *
                       b[static_cast<std::size_t>(b_outer[n] + b_start[r] + d)];
            ASSERT_NEAR(c[at], sum, 2e-5 * (1.0 + std::sqrt(static_cast<double>(sz.runs) * sz.length))) << m << "," << n;
          }
        // The gaps between C's rows are not written.
        for (int m = 0; m < sz.m; ++m)
          for (int g = sz.n; g < sz.n + 2; ++g) {
            const std::size_t at = static_cast<std::size_t>(m * (sz.n + 2) + g);
            EXPECT_EQ(c[at], before[at]);
          }
      }
    }
  }
}

TEST(MatrixProduct, TheKernelsAreNamedAndTheBestIsInUseByDefault) {
  EXPECT_TRUE(supported(Kernel::kPortable));
  EXPECT_TRUE(supported(best()));
  EXPECT_EQ(name(Kernel::kAvx512), "avx512");
  EXPECT_EQ(name(Kernel::kPortable), "portable");
  KernelGuard guard;
  EXPECT_TRUE(use(Kernel::kPortable));
  EXPECT_EQ(current(), Kernel::kPortable);
}

}  // namespace
}  // namespace railsan::nn::gemm
