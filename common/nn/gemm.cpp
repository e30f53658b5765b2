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

// tile[r * nr + j] = sum over k < kc of a[k * mr + r] * b_k[j], where b_k is b + k * nr in a
// packed panel, or b + depth[k] where the panel's columns lie side by side in the operand itself
// (read in place, not packed: a convolution's wide rows, a row-major matrix).
using MicroKernel = void (*)(int kc, const float* a, const float* b, float* tile);
using DirectKernel = void (*)(int kc, const float* a, const float* b, const Offset* depth, float* tile);

struct Tile {
  Kernel kind;
  int mr, nr;
  MicroKernel kernel;
  DirectKernel direct;
};

// The row of B at depth k: packed, or in place.
template <bool kDirect, int kNr>
inline const float* b_row(const float* b, const Offset* depth, int k) {
  if constexpr (kDirect) {
    return b + depth[k];
  } else {
    (void)depth;
    return b + static_cast<std::ptrdiff_t>(k) * kNr;
  }
}

template <bool kDirect>
void kernel_portable_t(int kc, const float* a, const float* b, const Offset* depth, float* tile) {
  constexpr int kMr = 4, kNr = 16;
  float acc[kMr][kNr] = {};
  for (int k = 0; k < kc; ++k, a += kMr) {
    const float* bk = b_row<kDirect, kNr>(b, depth, k);
    for (int r = 0; r < kMr; ++r) {
      const float ar = a[r];
      for (int j = 0; j < kNr; ++j) acc[r][j] += ar * bk[j];
    }
  }
  for (int r = 0; r < kMr; ++r) std::memcpy(tile + r * kNr, acc[r], sizeof acc[r]);
}
void kernel_portable(int kc, const float* a, const float* b, float* tile) {
  kernel_portable_t<false>(kc, a, b, nullptr, tile);
}
void kernel_portable_direct(int kc, const float* a, const float* b, const Offset* depth, float* tile) {
  kernel_portable_t<true>(kc, a, b, depth, tile);
}

#if defined(__x86_64__)
// 6 x 16: twelve accumulators, two loads of B and six broadcasts of A per depth step (16 ymm
// registers in all, the classic Haswell shape).
template <bool kDirect>
__attribute__((target("avx2,fma"))) inline void kernel_avx2_t(int kc, const float* a, const float* b, const Offset* depth,
                                                            float* tile) {
  __m256 c00 = _mm256_setzero_ps(), c01 = c00, c10 = c00, c11 = c00, c20 = c00, c21 = c00;
  __m256 c30 = c00, c31 = c00, c40 = c00, c41 = c00, c50 = c00, c51 = c00;
  for (int k = 0; k < kc; ++k, a += 6) {
    const float* bk = b_row<kDirect, 16>(b, depth, k);
    const __m256 b0 = _mm256_loadu_ps(bk), b1 = _mm256_loadu_ps(bk + 8);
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
__attribute__((target("avx2,fma"))) void kernel_avx2(int kc, const float* a, const float* b, float* tile) {
  kernel_avx2_t<false>(kc, a, b, nullptr, tile);
}
__attribute__((target("avx2,fma"))) void kernel_avx2_direct(int kc, const float* a, const float* b, const Offset* depth,
                                                            float* tile) {
  kernel_avx2_t<true>(kc, a, b, depth, tile);
}

// 8 x 32: sixteen zmm accumulators, two loads of B and eight broadcasts of A per depth step.
template <bool kDirect>
__attribute__((target("avx512f"))) inline void kernel_avx512_t(int kc, const float* a, const float* b, const Offset* depth,
                                                             float* tile) {
  __m512 c00 = _mm512_setzero_ps(), c01 = c00, c10 = c00, c11 = c00, c20 = c00, c21 = c00, c30 = c00, c31 = c00;
  __m512 c40 = c00, c41 = c00, c50 = c00, c51 = c00, c60 = c00, c61 = c00, c70 = c00, c71 = c00;
  for (int k = 0; k < kc; ++k, a += 8) {
    const float* bk = b_row<kDirect, 32>(b, depth, k);
    const __m512 b0 = _mm512_loadu_ps(bk), b1 = _mm512_loadu_ps(bk + 16);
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
__attribute__((target("avx512f"))) void kernel_avx512(int kc, const float* a, const float* b, float* tile) {
  kernel_avx512_t<false>(kc, a, b, nullptr, tile);
}
__attribute__((target("avx512f"))) void kernel_avx512_direct(int kc, const float* a, const float* b, const Offset* depth,
                                                             float* tile) {
  kernel_avx512_t<true>(kc, a, b, depth, tile);
}
#endif

Tile tile_of(Kernel kind) {
  switch (kind) {
#if defined(__x86_64__)
    case Kernel::kAvx512:
      return {kind, 8, 32, kernel_avx512, kernel_avx512_direct};
    case Kernel::kAvx2:
      return {kind, 6, 16, kernel_avx2, kernel_avx2_direct};
#endif
    default:
      return {Kernel::kPortable, 4, 16, kernel_portable, kernel_portable_direct};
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
    bool contiguous = true;
    for (int r = 1; r < n && contiguous; ++r) contiguous = outer[r] == outer[0] + r;
    if (contiguous && n == width) {
      const float* base = op.data + outer[0];
      for (int k = 0; k < kc; ++k) copy_row(base + depth[k], dst + k * width, width);
      continue;
    }
    if (contiguous) {  // a last, partial panel: its columns, then zeros
      const float* base = op.data + outer[0];
      for (int k = 0; k < kc; ++k) {
        float* out = dst + k * width;
        std::memcpy(out, base + depth[k], static_cast<std::size_t>(n) * sizeof(float));
        std::fill(out + n, out + width, 0.0f);
      }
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

// The products over runs (multiply_runs): a block of MB rows of A by NB rows of B, each C value
// summed in a vector of lanes over the runs and the lanes added at the end.
struct Runs {
  const float* a;
  const Offset *a_outer, *a_start;
  const float* b;
  const Offset *b_outer, *b_start;
  int runs, length;
};

template <int MB, int NB>
void runs_block_portable(const Runs& p, int m0, int n0, float* out) {
  float acc[MB][NB] = {};
  for (int s = 0; s < p.runs; ++s) {
    const float* a[MB];
    const float* b[NB];
    for (int i = 0; i < MB; ++i) a[i] = p.a + p.a_outer[m0 + i] + p.a_start[s];
    for (int j = 0; j < NB; ++j) b[j] = p.b + p.b_outer[n0 + j] + p.b_start[s];
    for (int d = 0; d < p.length; ++d)
      for (int i = 0; i < MB; ++i)
        for (int j = 0; j < NB; ++j) acc[i][j] += a[i][d] * b[j][d];
  }
  for (int i = 0; i < MB; ++i)
    for (int j = 0; j < NB; ++j) out[i * NB + j] = acc[i][j];
}

#if defined(__x86_64__)
template <int MB, int NB>
__attribute__((target("avx512f"))) void runs_block_avx512(const Runs& p, int m0, int n0, float* out) {
  __m512 acc[MB][NB];
  for (int i = 0; i < MB; ++i)
    for (int j = 0; j < NB; ++j) acc[i][j] = _mm512_setzero_ps();
  const int full = p.length / 16 * 16;
  const __mmask16 tail = static_cast<__mmask16>((1u << (p.length - full)) - 1u);
  for (int s = 0; s < p.runs; ++s) {
    const float* a[MB];
    const float* b[NB];
    for (int i = 0; i < MB; ++i) a[i] = p.a + p.a_outer[m0 + i] + p.a_start[s];
    for (int j = 0; j < NB; ++j) b[j] = p.b + p.b_outer[n0 + j] + p.b_start[s];
    for (int d = 0; d < full; d += 16) {
      __m512 bv[NB];
      for (int j = 0; j < NB; ++j) bv[j] = _mm512_loadu_ps(b[j] + d);
      for (int i = 0; i < MB; ++i) {
        const __m512 av = _mm512_loadu_ps(a[i] + d);
        for (int j = 0; j < NB; ++j) acc[i][j] = _mm512_fmadd_ps(av, bv[j], acc[i][j]);
      }
    }
    if (tail != 0) {
      __m512 bv[NB];
      for (int j = 0; j < NB; ++j) bv[j] = _mm512_maskz_loadu_ps(tail, b[j] + full);
      for (int i = 0; i < MB; ++i) {
        const __m512 av = _mm512_maskz_loadu_ps(tail, a[i] + full);
        for (int j = 0; j < NB; ++j) acc[i][j] = _mm512_fmadd_ps(av, bv[j], acc[i][j]);
      }
    }
  }
  for (int i = 0; i < MB; ++i)
    for (int j = 0; j < NB; ++j) {
      // The lanes added pairwise (GCC 12 warns inside _mm512_reduce_add_ps and the extracts).
      alignas(64) float l[16];
      _mm512_store_ps(l, acc[i][j]);
      float v[8];
      for (int h = 0; h < 8; ++h) v[h] = l[h] + l[h + 8];
      out[i * NB + j] = ((v[0] + v[1]) + (v[2] + v[3])) + ((v[4] + v[5]) + (v[6] + v[7]));
    }
}

template <int MB, int NB>
__attribute__((target("avx2,fma"))) void runs_block_avx2(const Runs& p, int m0, int n0, float* out) {
  __m256 acc[MB][NB];
  for (int i = 0; i < MB; ++i)
    for (int j = 0; j < NB; ++j) acc[i][j] = _mm256_setzero_ps();
  const int full = p.length / 8 * 8, rest = p.length - full;
  alignas(32) std::int32_t lanes[8];
  for (int l = 0; l < 8; ++l) lanes[l] = l < rest ? -1 : 0;
  const __m256i tail = _mm256_load_si256(reinterpret_cast<const __m256i*>(lanes));
  for (int s = 0; s < p.runs; ++s) {
    const float* a[MB];
    const float* b[NB];
    for (int i = 0; i < MB; ++i) a[i] = p.a + p.a_outer[m0 + i] + p.a_start[s];
    for (int j = 0; j < NB; ++j) b[j] = p.b + p.b_outer[n0 + j] + p.b_start[s];
    for (int d = 0; d < full; d += 8) {
      __m256 bv[NB];
      for (int j = 0; j < NB; ++j) bv[j] = _mm256_loadu_ps(b[j] + d);
      for (int i = 0; i < MB; ++i) {
        const __m256 av = _mm256_loadu_ps(a[i] + d);
        for (int j = 0; j < NB; ++j) acc[i][j] = _mm256_fmadd_ps(av, bv[j], acc[i][j]);
      }
    }
    if (rest != 0) {
      __m256 bv[NB];
      for (int j = 0; j < NB; ++j) bv[j] = _mm256_maskload_ps(b[j] + full, tail);
      for (int i = 0; i < MB; ++i) {
        const __m256 av = _mm256_maskload_ps(a[i] + full, tail);
        for (int j = 0; j < NB; ++j) acc[i][j] = _mm256_fmadd_ps(av, bv[j], acc[i][j]);
      }
    }
  }
  for (int i = 0; i < MB; ++i)
    for (int j = 0; j < NB; ++j) {
      alignas(32) float v[8];
      _mm256_store_ps(v, acc[i][j]);
      out[i * NB + j] = ((v[0] + v[1]) + (v[2] + v[3])) + ((v[4] + v[5]) + (v[6] + v[7]));
    }
}
#endif

template <int MB, int NB>
void runs_block(Kernel kind, const Runs& p, int m0, int n0, const Target& c, bool accumulate) {
  float out[MB * NB];
  switch (kind) {
#if defined(__x86_64__)
    case Kernel::kAvx512:
      runs_block_avx512<MB, NB>(p, m0, n0, out);
      break;
    case Kernel::kAvx2:
      runs_block_avx2<MB, NB>(p, m0, n0, out);
      break;
#endif
    default:
      runs_block_portable<MB, NB>(p, m0, n0, out);
  }
  for (int i = 0; i < MB; ++i)
    for (int j = 0; j < NB; ++j) {
      float& dst = c.data[c.rows[m0 + i] + c.cols[n0 + j]];
      dst = accumulate ? dst + out[i * NB + j] : out[i * NB + j];
    }
}

}  // namespace

void multiply_runs(int M, int N, int runs, int length, const RunOperand& a, const RunOperand& b, const Target& c,
                   bool accumulate) {
  if (M <= 0 || N <= 0) return;
  if (runs <= 0 || length <= 0) {
    if (!accumulate) {
      for (int m = 0; m < M; ++m)
        for (int n = 0; n < N; ++n) c.data[c.rows[m] + c.cols[n]] = 0.0f;
    }
    return;
  }
  // The runs in groups whose rows fit in L2 together (at most (M + N) * length floats a run;
  // a convolution's rows overlap within an image, so it is less): every block of C then reads
  // them from L2, not from memory. Each group's sums are added into C.
  constexpr std::size_t kGroupBytes = 256 * 1024;
  const std::size_t run_bytes = static_cast<std::size_t>(M + N) * static_cast<std::size_t>(length) * sizeof(float);
  const int group = static_cast<int>(std::clamp<std::size_t>(kGroupBytes / run_bytes, 1, static_cast<std::size_t>(runs)));
  const Kernel kind = active().kind;
  for (int s0 = 0; s0 < runs; s0 += group) {
    const Runs p{a.data, a.outer, a.start + s0, b.data, b.outer, b.start + s0, std::min(group, runs - s0), length};
    const bool add = accumulate || s0 > 0;
    int m = 0;
    for (; m + 4 <= M; m += 4) {
      int n = 0;
      for (; n + 4 <= N; n += 4) runs_block<4, 4>(kind, p, m, n, c, add);
      for (; n < N; ++n) runs_block<4, 1>(kind, p, m, n, c, add);
    }
    for (; m < M; ++m) {
      int n = 0;
      for (; n + 4 <= N; n += 4) runs_block<1, 4>(kind, p, m, n, c, add);
      for (; n < N; ++n) runs_block<1, 1>(kind, p, m, n, c, add);
    }
  }
}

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
  // Per panel of the B block: its first column in place (read directly), or null (packed).
  thread_local std::vector<const float*> b_direct;
  a_pack.resize(static_cast<std::size_t>(mc_max) * kKc);
  b_pack.resize(static_cast<std::size_t>(nc_max) * kKc);
  tile.resize(static_cast<std::size_t>(t.mr) * t.nr);
  b_direct.resize(static_cast<std::size_t>(nc_max / t.nr));
  for (int jc = 0; jc < N; jc += nc_max) {
    const int nc = std::min(nc_max, N - jc);
    const int panels = (nc + t.nr - 1) / t.nr;
    // A full panel whose columns are side by side in memory is read in place: the same values in
    // the same order as its packed copy, without the copy.
    int direct = 0;
    for (int p = 0; p < panels; ++p) {
      const Offset* outer = b.outer + jc + p * t.nr;
      bool side_by_side = (p + 1) * t.nr <= nc;
      for (int r = 1; r < t.nr && side_by_side; ++r) side_by_side = outer[r] == outer[0] + r;
      b_direct[static_cast<std::size_t>(p)] = side_by_side ? b.data + outer[0] : nullptr;
      direct += side_by_side;
    }
    for (int pc = 0; pc < D; pc += kKc) {
      const int kc = std::min(kKc, D - pc);
      const bool add = accumulate || pc > 0;
      if (direct == 0) {
        pack(b, jc, nc, pc, kc, t.nr, b_pack.data(), t.kind);
      } else {
        for (int p = 0; p < panels; ++p) {
          if (b_direct[static_cast<std::size_t>(p)] != nullptr) continue;
          pack(b, jc + p * t.nr, std::min(t.nr, nc - p * t.nr), pc, kc, t.nr,
               b_pack.data() + static_cast<std::ptrdiff_t>(p) * t.nr * kc, t.kind);
        }
      }
      for (int ic = 0; ic < M; ic += mc_max) {
        const int mc = std::min(mc_max, M - ic);
        pack(a, ic, mc, pc, kc, t.mr, a_pack.data(), t.kind);
        // A strip of MR rows sweeps the block's columns: the A panel stays in L1, B streams
        // from L2, and each row of C is stored front to back (C's rows are often far apart).
        for (int ir = 0; ir < mc; ir += t.mr) {
          const float* a_panel = a_pack.data() + static_cast<std::ptrdiff_t>(ir) * kc;
          for (int jr = 0; jr < nc; jr += t.nr) {
            const float* in_place = b_direct[static_cast<std::size_t>(jr / t.nr)];
            if (in_place != nullptr) {
              t.direct(kc, a_panel, in_place, b.depth + pc, tile.data());
            } else {
              t.kernel(kc, a_panel, b_pack.data() + static_cast<std::ptrdiff_t>(jr) * kc, tile.data());
            }
            store(tile.data(), t.nr, std::min(t.mr, mc - ir), std::min(t.nr, nc - jr), c, ic + ir, jc + jr, add, t.kind);
          }
        }
      }
    }
  }
}

int depth_block() { return kKc; }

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
