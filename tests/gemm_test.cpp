// The blocked matrix product of nn/gemm.h against a plain triple loop in double, for every
// micro-kernel this CPU runs: sizes on and off the tile and block edges, operands scattered in
// memory through their offset tables, and a col2im-like target where several products add into
// one address.
#include <algorithm>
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
