// gemm_bf16_kernels.h — the body of the bf16 matrix product (gemm_bf16.h), written once over a family's
// arithmetic `Dot` (bf16_dot.h: its dot product and its rounding) and instantiated twice: native
// (gemm_bf16_native.cpp, its region with AVX512-BF16) and emulated (gemm_bf16.cpp). Operands are rounded to bf16 while
// they are packed, as pairs along the summed index k (one 32-bit word holds k = 2p in its low half, 2p+1 in its high
// half; an odd last k pairs with 0); every sum is fp32. Blocking in the GotoBLAS order: a block of op(B) (up to kKc2
// pairs × as many columns as fill kBWords) packed as 16·NV-wide panels, a block of op(A) as rows of pairs (6 rows
// per tile), and a 6 × 64 register tile (24 accumulators). Operands are transposed where needed 16 × 16 words at a
// time in registers. gemm_core runs on the calling thread; gemm_team opens an OpenMP team and splits the product
// by columns or rows with the whole product's Blocking. Internal linkage only (see bf16_dot.h). Never reads outside
// its operands; a fixed summation order: results depend on nothing but the shapes.
#pragma once

#include "common/nn/kernels/avx512_target.h"

#if defined(RCAC_KERNELS_AVX512)
#include <immintrin.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "common/nn/kernels/bf16_dot.h"
#include "common/nn/parallel.h"

RCAC_AVX512_BEGIN

namespace rcac::nn::bf16 {
namespace {

constexpr int kMr = 6;      // rows of C per register tile
constexpr int kNr = 64;     // columns of C per register tile (4 vectors)
constexpr int kKc2 = 128;   // pairs of k per packed block of a wide B (256 values of k)
constexpr int kKc2Max = 1024;  // … of a narrow one
constexpr int kBWords = 1 << 17;  // words of one packed block of op(B) (512 KB: half of a Zen 5 core's L2)
constexpr int kMc = 96;     // rows of op(A) per packed block

inline __mmask16 lanes_mask(int n) { return n >= 16 ? __mmask16(0xffff) : n <= 0 ? __mmask16(0) : __mmask16((1u << n) - 1); }

// The 16 pairs (src[2q], src[2q+1]), q < 16, of n values (an odd n pairs with 0; none past n are read).
template <class Dot>
inline __m512i pairs16(const float* src, int n) {
  return Dot::halves(_mm512_maskz_loadu_ps(lanes_mask(n), src), _mm512_maskz_loadu_ps(lanes_mask(n - 16), src + 16));
}

// The 16 pairs (lo[j], hi[j]) of lanes j < n (hi may be null: zeros), 0 past n.
template <class Dot>
inline __m512i pairs_of_rows16(const float* lo, const float* hi, int n) {
  const __mmask16 m = lanes_mask(n);
  return Dot::pair(_mm512_maskz_loadu_ps(m, lo), hi ? _mm512_maskz_loadu_ps(m, hi) : _mm512_setzero_ps());
}

// r[i][l] ← r[l][i]: the 16×16 matrix of 32-bit words transposed by swapping its off-diagonal blocks of 8, 4, 2, 1.
struct TransposeIndex {
  alignas(64) int lo[4][16], hi[4][16];  // stage s swaps blocks of d = 8 >> s
  TransposeIndex() {
    for (int s = 0; s < 4; ++s)
      for (int l = 0, d = 8 >> s; l < 16; ++l) lo[s][l] = (l & d) ? 16 + l - d : l, hi[s][l] = (l & d) ? 16 + l : l + d;
  }
};
inline void transpose16(__m512i r[16]) {
  static const TransposeIndex idx;
#pragma GCC unroll 4
  for (int s = 0; s < 4; ++s) {
    const int d = 8 >> s;
    const __m512i il = _mm512_load_si512(idx.lo[s]), ih = _mm512_load_si512(idx.hi[s]);
#pragma GCC unroll 16
    for (int i = 0; i < 16; ++i) {
      if (i & d) continue;
      const __m512i a = r[i], b = r[i + d];
      r[i] = _mm512_permutex2var_epi32(a, il, b);
      r[i + d] = _mm512_permutex2var_epi32(a, ih, b);
    }
  }
}

// op(B)[k0 : k0 + kc][j0 : j0 + nc] as panels of `width` = 16·ceil(min(64, left)/16) columns: panel q holds
// [kc2][width] words (lanes along j), columns past nc and a k past kc zero.
template <class Dot>
inline void pack_b(uint32_t* dst, const float* B, int ldb, bool tb, int k0, int kc, int j0, int nc) {
  const int kc2 = (kc + 1) / 2;
  if (!tb) {  // op(B) row k is B's row k: pair two rows, lanes along j — each pair of rows read once, end to end
    for (int p = 0; p < kc2; ++p) {
      const float* lo = B + static_cast<size_t>(k0 + 2 * p) * ldb + j0;
      const float* hi = 2 * p + 1 < kc ? lo + ldb : nullptr;
      for (int q0 = 0; q0 < nc; q0 += kNr) {
        const int cols = std::min(kNr, nc - q0), width = (cols + 15) / 16 * 16;
        uint32_t* row = dst + static_cast<size_t>(q0) * kc2 + static_cast<size_t>(p) * width;  // panels before: kNr wide
        for (int j = 0; j < width; j += 16)
          _mm512_storeu_si512(row + j, pairs_of_rows16<Dot>(lo + q0 + j, hi ? hi + q0 + j : nullptr, cols - j));
      }
    }
    return;
  }
  // op(B)[k][j] = B[j][k]: column j's pairs are contiguous in memory; 16 columns × 16 pairs at a time, transposed,
  // each group of 16 columns read along k to its end before the next
  for (int q0 = 0; q0 < nc; q0 += kNr) {
    const int cols = std::min(kNr, nc - q0), width = (cols + 15) / 16 * 16;
    uint32_t* panel = dst + static_cast<size_t>(q0) * kc2;
    for (int j = 0; j < width; j += 16)
      for (int p0 = 0; p0 < kc2; p0 += 16) {
        __m512i r[16];
        for (int jj = 0; jj < 16; ++jj)
          r[jj] = j + jj < cols
                      ? pairs16<Dot>(B + static_cast<size_t>(j0 + q0 + j + jj) * ldb + k0 + 2 * p0, kc - 2 * p0)
                                : _mm512_setzero_si512();
        transpose16(r);
        for (int q = 0; q < 16 && p0 + q < kc2; ++q)
          _mm512_storeu_si512(panel + static_cast<size_t>(p0 + q) * width + j, r[q]);
      }
  }
}

// op(A)[i0 : i0 + mc][k0 : k0 + kc] as rows of kc2 words ([mc rounded up to 6][kc2]; rows past mc zero).
template <class Dot>
inline void pack_a(uint32_t* dst, const float* A, int lda, bool ta, int i0, int mc, int k0, int kc) {
  const int kc2 = (kc + 1) / 2, rows = (mc + kMr - 1) / kMr * kMr;
  if (!ta) {  // op(A) row i is A's row i: its pairs are contiguous
    for (int r = 0; r < rows; ++r) {
      uint32_t* row = dst + static_cast<size_t>(r) * kc2;
      if (r >= mc) {
        std::fill(row, row + kc2, 0u);
        continue;
      }
      const float* src = A + static_cast<size_t>(i0 + r) * lda + k0;
      for (int p = 0; p < kc2; p += 16)
        _mm512_mask_storeu_epi32(row + p, lanes_mask(kc2 - p), pairs16<Dot>(src + 2 * p, kc - 2 * p));
    }
    return;
  }
  // op(A)[i][k] = A[k][i]: pairs of two rows of A have lanes along i; 16 rows × 16 pairs at a time, transposed
  for (int p0 = 0; p0 < kc2; p0 += 16)
    for (int r0 = 0; r0 < rows; r0 += 16) {
      __m512i v[16];
      for (int q = 0; q < 16; ++q) {
        const int p = p0 + q;
        if (p >= kc2) {
          v[q] = _mm512_setzero_si512();
          continue;
        }
        const float* lo = A + static_cast<size_t>(k0 + 2 * p) * lda + i0 + r0;
        v[q] = pairs_of_rows16<Dot>(lo, 2 * p + 1 < kc ? lo + lda : nullptr, mc - r0);
      }
      transpose16(v);
      for (int r = 0; r < 16 && r0 + r < rows; ++r)
        _mm512_mask_storeu_epi32(dst + static_cast<size_t>(r0 + r) * kc2 + p0, lanes_mask(kc2 - p0), v[r]);
    }
}

// C[0:rows][0:cols] (+)= the 6 × 16·NV tile of the packed panels' product over kc2 pairs.
template <class Dot, int NV>
inline void tile(float* C, int ldc, const uint32_t* ap, const uint32_t* bp, int width, int kc2, int rows, int cols,
                 bool add) {
  __m512 acc[kMr][NV];
#pragma GCC unroll 6
  for (int r = 0; r < kMr; ++r)
#pragma GCC unroll 4
    for (int v = 0; v < NV; ++v) acc[r][v] = _mm512_setzero_ps();
  for (int p = 0; p < kc2; ++p) {
    __m512i b[NV];
#pragma GCC unroll 4
    for (int v = 0; v < NV; ++v) b[v] = _mm512_loadu_si512(bp + static_cast<size_t>(p) * width + 16 * v);
#pragma GCC unroll 6
    for (int r = 0; r < kMr; ++r) {
      const __m512i av = _mm512_set1_epi32(static_cast<int>(ap[static_cast<size_t>(r) * kc2 + p]));
#pragma GCC unroll 4
      for (int v = 0; v < NV; ++v) acc[r][v] = Dot::dp(acc[r][v], b[v], av);
    }
  }
  for (int r = 0; r < rows; ++r)
#pragma GCC unroll 4
    for (int v = 0; v < NV; ++v) {
      const __mmask16 m = lanes_mask(cols - 16 * v);
      if (!m) continue;
      float* c = C + static_cast<size_t>(r) * ldc + 16 * v;
      const __m512 x = add ? _mm512_add_ps(_mm512_maskz_loadu_ps(m, c), acc[r][v]) : acc[r][v];
      _mm512_mask_storeu_ps(c, m, x);
    }
}

template <class Dot>
inline void tile_any(float* C, int ldc, const uint32_t* ap, const uint32_t* bp, int width, int kc2, int rows, int cols,
                     bool add) {
  switch (width / 16) {
    case 4: return tile<Dot, 4>(C, ldc, ap, bp, width, kc2, rows, cols, add);
    case 3: return tile<Dot, 3>(C, ldc, ap, bp, width, kc2, rows, cols, add);
    case 2: return tile<Dot, 2>(C, ldc, ap, bp, width, kc2, rows, cols, add);
    default: return tile<Dot, 1>(C, ldc, ap, bp, width, kc2, rows, cols, add);
  }
}

// Blocks of op(B) of about kBWords: a narrow B (N ≤ 64·2) takes longer runs of k (up to kKc2Max pairs), a wide one
// as many columns as fill the block at kKc2 pairs — so that every row of A and B is read in long runs. Depends on N
// and K only: every split of C's rows sums each element in the same order.
struct Blocking {
  int kc2_max, nc_max;
};
inline Blocking blocking(int N, int K) {
  const int n_pad = (std::min(N, 4096) + kNr - 1) / kNr * kNr;
  const int kc2_max = std::min((K + 1) / 2, std::clamp(kBWords / n_pad, kKc2, kKc2Max));
  return {kc2_max, std::max(kNr, kBWords / kc2_max / kNr * kNr)};
}

// The calling thread's buffer for packed rows of op(A).
inline uint32_t* apack_for(int kc2_max) {
  thread_local std::vector<uint32_t> apack;
  apack.resize(static_cast<size_t>(kc2_max) * (kMc + 16));
  return apack.data();
}

// Rows [i_begin, i_end) of C (+)= op(A) · the packed block of op(B) (columns j0 + [0, nc), k0 + [0, kc)).
template <class Dot>
inline void rows_times_block(float* C, int ldc, const float* A, int lda, bool ta, const uint32_t* bpack,
                             uint32_t* apack, int i_begin, int i_end, int j0, int nc, int k0, int kc, bool add) {
  const int kc2 = (kc + 1) / 2;
  for (int i0 = i_begin; i0 < i_end; i0 += kMc) {
    const int mc = std::min(kMc, i_end - i0);
    pack_a<Dot>(apack, A, lda, ta, i0, mc, k0, kc);
    for (int q0 = 0; q0 < nc; q0 += kNr) {
      const int cols = std::min(kNr, nc - q0), width = (cols + 15) / 16 * 16;
      const uint32_t* bp = bpack + static_cast<size_t>(q0) * kc2;
      for (int r0 = 0; r0 < mc; r0 += kMr)
        tile_any<Dot>(C + static_cast<size_t>(i0 + r0) * ldc + j0 + q0, ldc, apack + static_cast<size_t>(r0) * kc2,
                      bp, width, kc2, std::min(kMr, mc - r0), cols, add);
    }
  }
}

// C (M×N, row stride ldc) = or += op(A) · op(B) as gemm.h's gemm(), on bf16 operands with fp32 sums, blocked as
// `bl` (blocking(N, K) unless a caller computing a part of a wider product passes the whole product's).
template <class Dot>
void gemm_core(float* C, int ldc, const float* A, int lda, const float* B, int ldb, int M, int N, int K, bool ta,
               bool tb, bool accumulate, Blocking bl) {
  thread_local std::vector<uint32_t> bpack;
  bpack.resize(static_cast<size_t>(bl.kc2_max) * bl.nc_max);
  uint32_t* apack = apack_for(bl.kc2_max);
  for (int j0 = 0; j0 < N; j0 += bl.nc_max) {
    const int nc = std::min(bl.nc_max, N - j0);
    for (int k0 = 0; k0 < K; k0 += 2 * bl.kc2_max) {
      const int kc = std::min(2 * bl.kc2_max, K - k0);
      pack_b<Dot>(bpack.data(), B, ldb, tb, k0, kc, j0, nc);
      rows_times_block<Dot>(C, ldc, A, lda, ta, bpack.data(), apack, 0, M, j0, nc, k0, kc, accumulate || k0 > 0);
    }
  }
}
template <class Dot>
void gemm_core(float* C, int ldc, const float* A, int lda, const float* B, int ldb, int M, int N, int K, bool ta,
               bool tb, bool accumulate) {
  gemm_core<Dot>(C, ldc, A, lda, B, ldb, M, N, K, ta, tb, accumulate, blocking(N, K));
}

// The same product on every thread of a new OpenMP team. Where op(B) is wide (at least two 64-column panels per
// thread), split by columns: each thread rounds and packs only its own panels, where splitting C's rows would have
// every thread pack all of op(B) — unless op(B) is transposed and smaller than C (K ≤ M), the decoder's forward
// 128 × 39 200 × 50, which a column split makes 1.3× slower on Zen 5 (rcac-bench nn). Otherwise by C's rows, as
// block_of (parallel.h) splits them.
// Either way every element is summed over the same blocks of k in the same order: the same bits as gemm_core.
template <class Dot>
void gemm_team(float* C, int ldc, const float* A, int lda, const float* B, int ldb, int M, int N, int K, bool ta,
               bool tb, bool accumulate) {
  const Blocking bl = blocking(N, K);
  const int panels = (N + kNr - 1) / kNr;
#pragma omp parallel
  {
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
    if (panels >= 2 * nt && (!tb || K > M)) {
      const Block mine = block_of(panels, t, nt);
      const int c0 = mine.begin * kNr, c1 = std::min(N, mine.end * kNr);
      const float* Bc = tb ? B + static_cast<size_t>(c0) * ldb : B + c0;
      gemm_core<Dot>(C + c0, ldc, A, lda, Bc, ldb, M, c1 - c0, K, ta, tb, accumulate, bl);
    } else {
      const Block rows = block_of(M, t, nt);
      const float* Ar = ta ? A + rows.begin : A + static_cast<size_t>(rows.begin) * lda;
      if (rows.end > rows.begin)
        gemm_core<Dot>(C + static_cast<size_t>(rows.begin) * ldc, ldc, Ar, lda, B, ldb, rows.end - rows.begin, N, K, ta,
                       tb, accumulate, bl);
    }
  }
}

}  // namespace
}  // namespace rcac::nn::bf16

RCAC_REGION_END
#endif
