#pragma once
// Single-precision matrix products for the network layers, C (+)= A * B^T, in the blocked scheme
// of GotoBLAS and BLIS: blocks of A and B are packed into narrow panels that an MR x NR
// micro-kernel streams from the caches, and each finished tile is added into C.
//
// Both operands and the destination are read and written through offset tables, element
// (o, d) at data[outer[o] + depth[d]]. So a convolution's image patches (im2col) are gathered
// straight into the panels the micro-kernel reads, never stored as a matrix, and the product for
// a convolution's input gradient is added back into the image (col2im) as its tiles are stored.
// Ordinary matrices are the tables i * stride (see `strided`).
//
// The micro-kernel is chosen at run time for the CPU: AVX-512 (8 x 32 tile) where the CPU has
// it, AVX2 with FMA (6 x 16), or portable C++ (4 x 16). Single-threaded; deterministic for a
// kernel (every sum runs over the depth in order, in blocks of the same size).
#include <cstddef>
#include <string>
#include <vector>

namespace railsan::nn::gemm {

using Offset = std::ptrdiff_t;

// An operand: element (o, d) = data[outer[o] + depth[d]]. o is a row of A or a column of C for
// B; d runs over the summed dimension.
struct Operand {
  const float* data = nullptr;
  const Offset* outer = nullptr;
  const Offset* depth = nullptr;
};

// The destination: element (m, n) = data[rows[m] + cols[n]]. Several (m, n) may share an address
// when the product accumulates (col2im): their values are added one after another.
struct Target {
  float* data = nullptr;
  const Offset* rows = nullptr;
  const Offset* cols = nullptr;
};

// C(m, n) = [C(m, n) if accumulate] + sum over d < D of A(m, d) * B(n, d), for m < M, n < N.
void multiply(int M, int N, int D, const Operand& a, const Operand& b, const Target& c, bool accumulate);

// An operand of multiply_runs: element (o, s, d) = data[outer[o] + start[s] + d].
struct RunOperand {
  const float* data = nullptr;
  const Offset* outer = nullptr;
  const Offset* start = nullptr;
};

// C(m, n) = [C(m, n) if accumulate] + sum over runs s < R and d < L of A(m, s, d) * B(n, s, d):
// a product whose depth lies in runs of L consecutive floats in both operands (a convolution's
// weight gradient, over each image's pixels). Each C value is a dot product summed in vector
// lanes, with no packing; its sums run in another order than multiply's.
void multiply_runs(int M, int N, int runs, int length, const RunOperand& a, const RunOperand& b, const Target& c,
                   bool accumulate);

// The depth of one block of multiply: a product over D <= depth_block() sums each C value in one
// pass from zero and then adds it to C (or writes it), so C + product is the same float as it.
int depth_block();

// The offset table 0, step, 2 step, ... (n entries).
std::vector<Offset> strided(int n, Offset step);

enum class Kernel { kPortable, kAvx2, kAvx512 };
// The fastest kernel this CPU runs; the one in use (the fastest unless use() chose another).
Kernel best();
Kernel current();
// Selects a kernel (for tests and benchmarks); false, and no change, if the CPU lacks it.
bool use(Kernel kernel);
bool supported(Kernel kernel);
std::string name(Kernel kernel);

}  // namespace railsan::nn::gemm
