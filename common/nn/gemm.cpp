#include "nn/gemm.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <limits>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace railsan::nn::gemm {

namespace {

// Block sizes: a KC x NR panel of B (32 KB for NR = 32) stays in L1, an MC x KC block of A
// (128 KB) and a KC x NC block of B (1 MB) in L2.
constexpr int kKc = 256;
constexpr int kMcRows = 128;
constexpr int kNcCols = 1024;

// tile[r * nr + j] = sum over k < kc of a[k * mr + r] * b[k * nr + j].
using MicroKernel = void (*)(int kc, const float* a, const float* b, float* tile);

struct Tile {
  Kernel kind;
  int mr, nr;
  MicroKernel kernel;
};

void kernel_portable(int kc, const float* a, const float* b, float* tile) {
  constexpr int kMr = 4, kNr = 16;
  float acc[kMr][kNr] = {};
  for (int k = 0; k < kc; ++k, a += kMr, b += kNr) {
    for (int r = 0; r < kMr; ++r) {
      const float ar = a[r];
      for (int j = 0; j < kNr; ++j) acc[r][j] += ar * b[j];
    }
  }
  for (int r = 0; r < kMr; ++r) std::memcpy(tile + r * kNr, acc[r], sizeof acc[r]);
}

#if defined(__x86_64__)
// 6 x 16: twelve accumulators, two loads of B and six broadcasts of A per depth step (16 ymm
// registers in all, the classic Haswell shape).
__attribute__((target("avx2,fma"))) void kernel_avx2(int kc, const float* a, const float* b, float* tile) {
  __m256 c00 = _mm256_setzero_ps(), c01 = c00, c10 = c00, c11 = c00, c20 = c00, c21 = c00;
  __m256 c30 = c00, c31 = c00, c40 = c00, c41 = c00, c50 = c00, c51 = c00;
  for (int k = 0; k < kc; ++k, a += 6, b += 16) {
    const __m256 b0 = _mm256_loadu_ps(b), b1 = _mm256_loadu_ps(b + 8);
    __m256 ar = _mm256_broadcast_ss(a + 0);
    c00 = _mm256_fmadd_ps(ar, b0, c00), c01 = _mm256_fmadd_ps(ar, b1, c01);
    ar = _mm256_broadcast_ss(a + 1);
    c10 = _mm256_fmadd_ps(ar, b0, c10), c11 = _mm256_fmadd_ps(ar, b1, c11);
    ar = _mm256_broadcast_ss(a + 2);
    c20 = _mm256_fmadd_ps(ar, b0, c20), c21 = _mm256_fmadd_ps(ar, b1, c21);
    ar = _mm256_broadcast_ss(a + 3);
    c30 = _mm256_fmadd_ps(ar, b0, c30), c31 = _mm256_fmadd_ps(ar, b1, c31);
    ar = _mm256_broadcast_ss(a + 4);
    c40 = _mm256_fmadd_ps(ar, b0, c40), c41 = _mm256_fmadd_ps(ar, b1, c41);
    ar = _mm256_broadcast_ss(a + 5);
    c50 = _mm256_fmadd_ps(ar, b0, c50), c51 = _mm256_fmadd_ps(ar, b1, c51);
  }
  _mm256_storeu_ps(tile + 0, c00), _mm256_storeu_ps(tile + 8, c01);
  _mm256_storeu_ps(tile + 16, c10), _mm256_storeu_ps(tile + 24, c11);
  _mm256_storeu_ps(tile + 32, c20), _mm256_storeu_ps(tile + 40, c21);
  _mm256_storeu_ps(tile + 48, c30), _mm256_storeu_ps(tile + 56, c31);
  _mm256_storeu_ps(tile + 64, c40), _mm256_storeu_ps(tile + 72, c41);
  _mm256_storeu_ps(tile + 80, c50), _mm256_storeu_ps(tile + 88, c51);
}

// 8 x 32: sixteen zmm accumulators, two loads of B and eight broadcasts of A per depth step.
__attribute__((target("avx512f"))) void kernel_avx512(int kc, const float* a, const float* b, float* tile) {
  __m512 c00 = _mm512_setzero_ps(), c01 = c00, c10 = c00, c11 = c00, c20 = c00, c21 = c00, c30 = c00, c31 = c00;
  __m512 c40 = c00, c41 = c00, c50 = c00, c51 = c00, c60 = c00, c61 = c00, c70 = c00, c71 = c00;
  for (int k = 0; k < kc; ++k, a += 8, b += 32) {
    const __m512 b0 = _mm512_loadu_ps(b), b1 = _mm512_loadu_ps(b + 16);
    __m512 ar = _mm512_set1_ps(a[0]);
    c00 = _mm512_fmadd_ps(ar, b0, c00), c01 = _mm512_fmadd_ps(ar, b1, c01);
    ar = _mm512_set1_ps(a[1]);
    c10 = _mm512_fmadd_ps(ar, b0, c10), c11 = _mm512_fmadd_ps(ar, b1, c11);
    ar = _mm512_set1_ps(a[2]);
    c20 = _mm512_fmadd_ps(ar, b0, c20), c21 = _mm512_fmadd_ps(ar, b1, c21);
    ar = _mm512_set1_ps(a[3]);
    c30 = _mm512_fmadd_ps(ar, b0, c30), c31 = _mm512_fmadd_ps(ar, b1, c31);
    ar = _mm512_set1_ps(a[4]);
    c40 = _mm512_fmadd_ps(ar, b0, c40), c41 = _mm512_fmadd_ps(ar, b1, c41);
    ar = _mm512_set1_ps(a[5]);
    c50 = _mm512_fmadd_ps(ar, b0, c50), c51 = _mm512_fmadd_ps(ar, b1, c51);
    ar = _mm512_set1_ps(a[6]);
    c60 = _mm512_fmadd_ps(ar, b0, c60), c61 = _mm512_fmadd_ps(ar, b1, c61);
    ar = _mm512_set1_ps(a[7]);
    c70 = _mm512_fmadd_ps(ar, b0, c70), c71 = _mm512_fmadd_ps(ar, b1, c71);
  }
  _mm512_storeu_ps(tile + 0, c00), _mm512_storeu_ps(tile + 16, c01);
  _mm512_storeu_ps(tile + 32, c10), _mm512_storeu_ps(tile + 48, c11);
  _mm512_storeu_ps(tile + 64, c20), _mm512_storeu_ps(tile + 80, c21);
  _mm512_storeu_ps(tile + 96, c30), _mm512_storeu_ps(tile + 112, c31);
  _mm512_storeu_ps(tile + 128, c40), _mm512_storeu_ps(tile + 144, c41);
  _mm512_storeu_ps(tile + 160, c50), _mm512_storeu_ps(tile + 176, c51);
  _mm512_storeu_ps(tile + 192, c60), _mm512_storeu_ps(tile + 208, c61);
  _mm512_storeu_ps(tile + 224, c70), _mm512_storeu_ps(tile + 240, c71);
}
#endif

Tile tile_of(Kernel kind) {
  switch (kind) {
#if defined(__x86_64__)
    case Kernel::kAvx512:
      return {kind, 8, 32, kernel_avx512};
    case Kernel::kAvx2:
      return {kind, 6, 16, kernel_avx2};
#endif
    default:
      return {Kernel::kPortable, 4, 16, kernel_portable};
  }
}

Kernel detect() {
#if defined(__x86_64__)
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f")) return Kernel::kAvx512;
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return Kernel::kAvx2;
#endif
  return Kernel::kPortable;
}

Tile& active() {
  static Tile tile = tile_of(detect());
  return tile;
}

// The offsets of a panel relative to its first one, as 32-bit indices for the gather and scatter
// instructions; false if they do not fit.
bool relative_indices(const Offset* offsets, int n, std::int32_t* out) {
  for (int r = 0; r < n; ++r) {
    const Offset d = offsets[r] - offsets[0];
    if (d < std::numeric_limits<std::int32_t>::min() || d > std::numeric_limits<std::int32_t>::max()) return false;
    out[r] = static_cast<std::int32_t>(d);
  }
  return true;
}

#if defined(__x86_64__)
// A full panel whose elements are scattered (strided patches): per group of eight outer indices
// and depth step, one eight-lane load where the group is contiguous, else an eight-lane gather.
__attribute__((target("avx2,fma"))) void gather_panel_avx2(const float* base, const std::int32_t* index,
                                                           const Offset* depth, int kc, int width, float* dst) {
  for (int g = 0; g < width; g += 8) {
    bool run = true;
    for (int r = 1; r < 8 && run; ++r) run = index[g + r] == index[g] + r;
    if (run) {
      const float* first = base + index[g];
      for (int k = 0; k < kc; ++k) _mm256_storeu_ps(dst + k * width + g, _mm256_loadu_ps(first + depth[k]));
    } else {
      const __m256i idx = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(index + g));
      for (int k = 0; k < kc; ++k) _mm256_storeu_ps(dst + k * width + g, _mm256_i32gather_ps(base + depth[k], idx, 4));
    }
  }
}

// Eight rows r (at src[r]) by eight depths, transposed into dst[k * width + r].
__attribute__((target("avx2,fma"))) inline void transpose8(const float* const* src, int k, float* dst, int width) {
  const __m256 r0 = _mm256_loadu_ps(src[0] + k), r1 = _mm256_loadu_ps(src[1] + k), r2 = _mm256_loadu_ps(src[2] + k),
               r3 = _mm256_loadu_ps(src[3] + k), r4 = _mm256_loadu_ps(src[4] + k), r5 = _mm256_loadu_ps(src[5] + k),
               r6 = _mm256_loadu_ps(src[6] + k), r7 = _mm256_loadu_ps(src[7] + k);
  const __m256 t0 = _mm256_unpacklo_ps(r0, r1), t1 = _mm256_unpackhi_ps(r0, r1), t2 = _mm256_unpacklo_ps(r2, r3),
               t3 = _mm256_unpackhi_ps(r2, r3), t4 = _mm256_unpacklo_ps(r4, r5), t5 = _mm256_unpackhi_ps(r4, r5),
               t6 = _mm256_unpacklo_ps(r6, r7), t7 = _mm256_unpackhi_ps(r6, r7);
  const __m256 u0 = _mm256_shuffle_ps(t0, t2, 0x44), u1 = _mm256_shuffle_ps(t0, t2, 0xEE),
               u2 = _mm256_shuffle_ps(t1, t3, 0x44), u3 = _mm256_shuffle_ps(t1, t3, 0xEE),
               u4 = _mm256_shuffle_ps(t4, t6, 0x44), u5 = _mm256_shuffle_ps(t4, t6, 0xEE),
               u6 = _mm256_shuffle_ps(t5, t7, 0x44), u7 = _mm256_shuffle_ps(t5, t7, 0xEE);
  _mm256_storeu_ps(dst + 0 * width, _mm256_permute2f128_ps(u0, u4, 0x20));
  _mm256_storeu_ps(dst + 1 * width, _mm256_permute2f128_ps(u1, u5, 0x20));
  _mm256_storeu_ps(dst + 2 * width, _mm256_permute2f128_ps(u2, u6, 0x20));
  _mm256_storeu_ps(dst + 3 * width, _mm256_permute2f128_ps(u3, u7, 0x20));
  _mm256_storeu_ps(dst + 4 * width, _mm256_permute2f128_ps(u0, u4, 0x31));
  _mm256_storeu_ps(dst + 5 * width, _mm256_permute2f128_ps(u1, u5, 0x31));
  _mm256_storeu_ps(dst + 6 * width, _mm256_permute2f128_ps(u2, u6, 0x31));
  _mm256_storeu_ps(dst + 7 * width, _mm256_permute2f128_ps(u3, u7, 0x31));
}

// A full panel whose depth runs [k0, k1) are contiguous in memory (rows of a row-major matrix):
// transposed eight by eight.
__attribute__((target("avx2,fma"))) void transpose_run_avx2(const float* data, const Offset* outer, Offset start, int k0,
                                                            int k1, int width, float* dst) {
  const float* src[64];
  for (int r = 0; r < width; ++r) src[r] = data + outer[r] + start - k0;
  int k = k0;
  for (; k + 8 <= k1; k += 8)
    for (int g = 0; g < width; g += 8) transpose8(src + g, k, dst + k * width + g, width);
  for (; k < k1; ++k)
    for (int r = 0; r < width; ++r) dst[k * width + r] = src[r][k];
}
#endif

#if defined(__x86_64__)
// Adds the rows of a tile into targets whose columns are scattered (col2im): sixteen-lane
// gather, add, scatter. The columns of one row are distinct addresses, so lanes never collide;
// rows are added one after another, as the scalar loop does.
__attribute__((target("avx512f"))) void scatter_add_avx512(const float* tile, int stride, int mr, int nr,
                                                           float* const* rows, const std::int32_t* index) {
  for (int r = 0; r < mr; ++r, tile += stride) {
    for (int g = 0; g < nr; g += 16) {
      const __m512i idx = _mm512_loadu_si512(index + g);
      const __m512 sum = _mm512_add_ps(_mm512_i32gather_ps(idx, rows[r], 4), _mm512_loadu_ps(tile + g));
      _mm512_i32scatter_ps(rows[r], idx, sum, 4);
    }
  }
}
#endif

// Copies `width` floats (a whole panel row, where an operand's outer indices are contiguous). The
// panel widths of the kernels get copies of a constant size, which the compiler inlines (a call
// to memcpy per row of 32 floats cost 7% of the fast network's update).
inline void copy_row(const float* __restrict src, float* __restrict dst, int width) {
  switch (width) {
    case 32:
      std::memcpy(dst, src, 32 * sizeof(float));
      return;
    case 16:
      std::memcpy(dst, src, 16 * sizeof(float));
      return;
    case 8:
      std::memcpy(dst, src, 8 * sizeof(float));
      return;
    default:
      for (int r = 0; r < width; ++r) dst[r] = src[r];
  }
}

// Packs outer indices [o0, o0 + count) and depths [d0, d0 + kc) of an operand into panels of
// `width` outer indices: dst[(p * kc + k) * width + r] = op(o0 + p * width + r, d0 + k), zero past
// `count` (the kernel then computes rows or columns that the store drops). Three ways, by how
// the operand lies in memory: panel rows that are contiguous are copied; depths that run
// contiguously (by 16 or more on average) are transposed in 8 x 8 blocks; the rest is gathered.
void pack(const Operand& op, int o0, int count, int d0, int kc, int width, float* dst, Kernel kind) {
  const Offset* depth = op.depth + d0;
  int runs = 1;
  for (int k = 1; k < kc; ++k) runs += depth[k] != depth[k - 1] + 1;
  const bool transpose = kind != Kernel::kPortable && kc >= 16 * runs;
  const Offset* outer_all = op.outer + o0;
  // Outer indices contiguous over the whole block (a row-major B, a column-major A): each depth's
  // row is read front to back across the panels, which the prefetcher follows.
  bool contiguous_block = count % width == 0;
  for (int r = 1; r < count && contiguous_block; ++r) contiguous_block = outer_all[r] == outer_all[0] + r;
  if (contiguous_block) {
    const std::ptrdiff_t panel = static_cast<std::ptrdiff_t>(kc) * width;
    for (int k = 0; k < kc; ++k) {
      const float* row = op.data + outer_all[0] + depth[k];
      for (int p0 = 0; p0 < count; p0 += width) copy_row(row + p0, dst + (p0 / width) * panel + k * width, width);
    }
    return;
  }
  std::int32_t index[64];
  for (int p0 = 0; p0 < count; p0 += width, dst += static_cast<std::ptrdiff_t>(kc) * width) {
    const int n = std::min(width, count - p0);
    const Offset* outer = op.outer + o0 + p0;
    bool contiguous = n == width;
    for (int r = 1; r < n && contiguous; ++r) contiguous = outer[r] == outer[0] + r;
    if (contiguous) {
      const float* base = op.data + outer[0];
      for (int k = 0; k < kc; ++k) copy_row(base + depth[k], dst + k * width, width);
      continue;
    }
#if defined(__x86_64__)
    const bool full = n == width && width % 8 == 0 && width <= 64;
    if (full && transpose) {
      for (int k0 = 0; k0 < kc;) {
        int k1 = k0 + 1;
        while (k1 < kc && depth[k1] == depth[k1 - 1] + 1) ++k1;
        transpose_run_avx2(op.data, outer, depth[k0], k0, k1, width, dst);
        k0 = k1;
      }
      continue;
    }
    if (full && kind != Kernel::kPortable && relative_indices(outer, n, index)) {
      gather_panel_avx2(op.data + outer[0], index, depth, kc, width, dst);
      continue;
    }
#endif
    for (int k = 0; k < kc; ++k) {
      const float* base = op.data + depth[k];
      float* out = dst + k * width;
      for (int r = 0; r < n; ++r) out[r] = base[outer[r]];
      for (int r = n; r < width; ++r) out[r] = 0.0f;
    }
  }
}

// Adds (or writes) the first mr x nr values of a tile (rows of `stride`) into the target at (m0, n0).
void store(const float* __restrict tile, int stride, int mr, int nr, const Target& c, int m0, int n0, bool add,
           Kernel kind) {
  const Offset* cols = c.cols + n0;
  bool contiguous = true;
  for (int j = 1; j < nr && contiguous; ++j) contiguous = cols[j] == cols[0] + j;
  if (!contiguous && add) {
    // Columns in runs (col2im of a stride-1 or space-to-depth image: runs of an output row):
    // each run is one short contiguous add.
    int starts[65], runs = 0;
    starts[0] = 0;
    for (int j = 1; j < nr; ++j)
      if (cols[j] != cols[j - 1] + 1) starts[++runs] = j;
    starts[++runs] = nr;
    if (runs * 4 <= nr) {
      for (int r = 0; r < mr; ++r, tile += stride) {
        float* row = c.data + c.rows[m0 + r];
        for (int i = 0; i < runs; ++i) {
          float* __restrict out = row + cols[starts[i]];
          const float* in = tile + starts[i];
          const int len = starts[i + 1] - starts[i];
          for (int j = 0; j < len; ++j) out[j] += in[j];
        }
      }
      return;
    }
  }
#if defined(__x86_64__)
  std::int32_t index[64];
  if (!contiguous && add && kind == Kernel::kAvx512 && nr % 16 == 0 && nr <= 64 && relative_indices(cols, nr, index)) {
    float* rows[64];
    for (int r = 0; r < mr; ++r) rows[r] = c.data + c.rows[m0 + r] + cols[0];
    scatter_add_avx512(tile, stride, mr, nr, rows, index);
    return;
  }
#endif
  for (int r = 0; r < mr; ++r, tile += stride) {
    float* row = c.data + c.rows[m0 + r];
    if (contiguous) {
      float* __restrict out = row + cols[0];
      if (add) {
        for (int j = 0; j < nr; ++j) out[j] += tile[j];
      } else {
        for (int j = 0; j < nr; ++j) out[j] = tile[j];
      }
    } else if (add) {
      for (int j = 0; j < nr; ++j) row[cols[j]] += tile[j];
    } else {
      for (int j = 0; j < nr; ++j) row[cols[j]] = tile[j];
    }
  }
}

}  // namespace

std::vector<Offset> strided(int n, Offset step) {
  std::vector<Offset> t(static_cast<std::size_t>(std::max(n, 0)));
  for (std::size_t i = 0; i < t.size(); ++i) t[i] = static_cast<Offset>(i) * step;
  return t;
}

void multiply(int M, int N, int D, const Operand& a, const Operand& b, const Target& c, bool accumulate) {
  if (M <= 0 || N <= 0) return;
  if (D <= 0) {
    if (!accumulate) {
      for (int m = 0; m < M; ++m)
        for (int n = 0; n < N; ++n) c.data[c.rows[m] + c.cols[n]] = 0.0f;
    }
    return;
  }
  const Tile t = active();
  const int mc_max = (kMcRows / t.mr) * t.mr, nc_max = (kNcCols / t.nr) * t.nr;
  thread_local std::vector<float> a_pack, b_pack, tile;
  a_pack.resize(static_cast<std::size_t>(mc_max) * kKc);
  b_pack.resize(static_cast<std::size_t>(nc_max) * kKc);
  tile.resize(static_cast<std::size_t>(t.mr) * t.nr);
  for (int jc = 0; jc < N; jc += nc_max) {
    const int nc = std::min(nc_max, N - jc);
    for (int pc = 0; pc < D; pc += kKc) {
      const int kc = std::min(kKc, D - pc);
      const bool add = accumulate || pc > 0;
      pack(b, jc, nc, pc, kc, t.nr, b_pack.data(), t.kind);
      for (int ic = 0; ic < M; ic += mc_max) {
        const int mc = std::min(mc_max, M - ic);
        pack(a, ic, mc, pc, kc, t.mr, a_pack.data(), t.kind);
        // A strip of MR rows sweeps the block's columns: the A panel stays in L1, B streams
        // from L2, and each row of C is stored front to back (C's rows are often far apart).
        for (int ir = 0; ir < mc; ir += t.mr) {
          const float* a_panel = a_pack.data() + static_cast<std::ptrdiff_t>(ir) * kc;
          for (int jr = 0; jr < nc; jr += t.nr) {
            t.kernel(kc, a_panel, b_pack.data() + static_cast<std::ptrdiff_t>(jr) * kc, tile.data());
            store(tile.data(), t.nr, std::min(t.mr, mc - ir), std::min(t.nr, nc - jr), c, ic + ir, jc + jr, add, t.kind);
          }
        }
      }
    }
  }
}

Kernel best() { return detect(); }
Kernel current() { return active().kind; }
bool supported(Kernel kernel) {
  if (kernel == Kernel::kPortable) return true;
  const Kernel b = best();
  return b == Kernel::kAvx512 || b == kernel;
}
bool use(Kernel kernel) {
  if (!supported(kernel)) return false;
  active() = tile_of(kernel);
  return true;
}
std::string name(Kernel kernel) {
  switch (kernel) {
    case Kernel::kAvx512:
      return "avx512";
    case Kernel::kAvx2:
      return "avx2";
    case Kernel::kPortable:
      break;
  }
  return "portable";
}

}  // namespace railsan::nn::gemm
