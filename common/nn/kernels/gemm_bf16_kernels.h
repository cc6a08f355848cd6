// gemm_bf16_kernels.h — the body of the bf16 matrix product (gemm_bf16.h), written once over the dot product `Dot`
// (bf16_dot.h) and instantiated twice: native (gemm_bf16_native.cpp, built with -mavx512bf16) and emulated
// (gemm_bf16.cpp). Operands are rounded to bf16 while they are packed, as pairs along the summed index k (one
// 32-bit word holds k = 2p in its low half, 2p+1 in its high half; an odd last k pairs with 0); every sum is fp32.
// Blocking in the GotoBLAS order: a block of op(B) (kKc2 pairs × kNc columns) packed as 16·NV-wide panels, a
// block of op(A) as 6-row panels, and a 6 × 64 register tile (24 accumulators). Internal linkage only (see
// bf16_dot.h). Never reads outside its operands; a fixed summation order: results depend on nothing but the shapes.
#pragma once

#if defined(__AVX512F__)
#include <immintrin.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "common/nn/kernels/bf16_dot.h"

namespace rcac::nn::bf16 {
namespace {

constexpr int kMr = 6;      // rows of C per register tile
constexpr int kNr = 64;     // columns of C per register tile (4 vectors)
constexpr int kKc2 = 128;   // pairs of k per packed block (256 values of k)
constexpr int kNc = 512;    // columns of op(B) per packed block
constexpr int kMc = 96;     // rows of op(A) per packed block

inline __mmask16 lanes_mask(int n) { return n >= 16 ? __mmask16(0xffff) : n <= 0 ? __mmask16(0) : __mmask16((1u << n) - 1); }

// dst[p] = the pair (src[2p], src[2p+1]) for p < pairs; src holds n ≥ 2·pairs − 1 values (an odd n pairs with 0).
inline void words_of_row(uint32_t* dst, const float* src, int n, int pairs) {
  for (int p = 0; p < pairs; p += 16) {
    const int base = 2 * p;
    const __m512 f0 = _mm512_maskz_loadu_ps(lanes_mask(n - base), src + base);
    const __m512 f1 = _mm512_maskz_loadu_ps(lanes_mask(n - base - 16), src + base + 16);
    const __m256i h0 = _mm512_cvtepi32_epi16(_mm512_srli_epi32(round_hi(f0), 16));
    const __m256i h1 = _mm512_cvtepi32_epi16(_mm512_srli_epi32(round_hi(f1), 16));
    const __m512i w = _mm512_inserti64x4(_mm512_castsi256_si512(h0), h1, 1);
    _mm512_mask_storeu_epi32(dst + p, lanes_mask(pairs - p), w);
  }
}

// dst[j] = the pair (lo[j], hi[j]) for j < n (hi may be null: zeros).
inline void words_of_rows(uint32_t* dst, const float* lo, const float* hi, int n) {
  for (int j = 0; j < n; j += 16) {
    const __mmask16 m = lanes_mask(n - j);
    const __m512i a = _mm512_srli_epi32(round_hi(_mm512_maskz_loadu_ps(m, lo + j)), 16);
    const __m512i b = hi ? round_hi(_mm512_maskz_loadu_ps(m, hi + j)) : _mm512_setzero_si512();
    _mm512_mask_storeu_epi32(dst + j, m, _mm512_or_si512(a, b));
  }
}

// op(B)[k0 : k0 + kc][j0 : j0 + nc] as panels of `width` = 16·ceil(min(64, left)/16) columns: panel q holds
// [kc2][width] words, columns past nc and a k past kc zero. tmp: max(kc2, 16) words.
inline void pack_b(uint32_t* dst, const float* B, int ldb, bool tb, int k0, int kc, int j0, int nc, uint32_t* tmp) {
  const int kc2 = (kc + 1) / 2;
  for (int q0 = 0; q0 < nc; q0 += kNr) {
    const int cols = std::min(kNr, nc - q0), width = (cols + 15) / 16 * 16;
    uint32_t* panel = dst + static_cast<size_t>(q0) * kc2;  // earlier panels are kNr wide
    if (!tb) {  // op(B) row k is B's row k: pair two rows, lanes along j
      for (int p = 0; p < kc2; ++p) {
        const float* lo = B + static_cast<size_t>(k0 + 2 * p) * ldb + j0 + q0;
        const float* hi = 2 * p + 1 < kc ? lo + ldb : nullptr;
        uint32_t* row = panel + static_cast<size_t>(p) * width;
        words_of_rows(row, lo, hi, cols);
        std::fill(row + cols, row + width, 0u);
      }
    } else {  // op(B)[k][j] = B[j][k]: column j's pairs are contiguous in memory; scattered into the panel
      for (int j = 0; j < width; ++j) {
        if (j < cols)
          words_of_row(tmp, B + static_cast<size_t>(j0 + q0 + j) * ldb + k0, kc, kc2);
        else
          std::fill(tmp, tmp + kc2, 0u);
        for (int p = 0; p < kc2; ++p) panel[static_cast<size_t>(p) * width + j] = tmp[p];
      }
    }
  }
}

// op(A)[i0 : i0 + mc][k0 : k0 + kc] as 6-row panels [kc2][6] (rows past mc zero). tmp: max(kc2, 16) words, and
// for ta 16·6 more.
inline void pack_a(uint32_t* dst, const float* A, int lda, bool ta, int i0, int mc, int k0, int kc, uint32_t* tmp) {
  const int kc2 = (kc + 1) / 2;
  for (int r0 = 0; r0 < mc; r0 += kMr) {
    uint32_t* panel = dst + static_cast<size_t>(r0) * kc2;
    const int rows = std::min(kMr, mc - r0);
    if (!ta) {  // op(A) row i is A's row i: its pairs are contiguous
      for (int r = 0; r < kMr; ++r) {
        if (r < rows)
          words_of_row(tmp, A + static_cast<size_t>(i0 + r0 + r) * lda + k0, kc, kc2);
        else
          std::fill(tmp, tmp + kc2, 0u);
        for (int p = 0; p < kc2; ++p) panel[p * kMr + r] = tmp[p];
      }
    } else {  // op(A)[i][k] = A[k][i]: pair two rows of A, lanes along i
      for (int p = 0; p < kc2; ++p) {
        const float* lo = A + static_cast<size_t>(k0 + 2 * p) * lda + i0 + r0;
        const float* hi = 2 * p + 1 < kc ? lo + lda : nullptr;
        words_of_rows(tmp, lo, hi, rows);
        std::fill(tmp + rows, tmp + kMr, 0u);
        std::copy(tmp, tmp + kMr, panel + p * kMr);
      }
    }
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
    const uint32_t* a = ap + p * kMr;
#pragma GCC unroll 6
    for (int r = 0; r < kMr; ++r) {
      const __m512i av = _mm512_set1_epi32(static_cast<int>(a[r]));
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

// C (M×N, row stride ldc) = or += op(A) · op(B) as gemm.h's gemm(), on bf16 operands with fp32 sums.
template <class Dot>
void gemm_core(float* C, int ldc, const float* A, int lda, const float* B, int ldb, int M, int N, int K, bool ta,
               bool tb, bool accumulate) {
  thread_local std::vector<uint32_t> bpack, apack, tmp;
  bpack.resize(static_cast<size_t>(kKc2) * kNc);
  apack.resize(static_cast<size_t>(kKc2) * ((kMc + kMr - 1) / kMr * kMr));
  tmp.resize(kKc2 + 16 * kMr);
  for (int j0 = 0; j0 < N; j0 += kNc) {
    const int nc = std::min(kNc, N - j0);
    for (int k0 = 0; k0 < K; k0 += 2 * kKc2) {
      const int kc = std::min(2 * kKc2, K - k0), kc2 = (kc + 1) / 2;
      const bool add = accumulate || k0 > 0;
      pack_b(bpack.data(), B, ldb, tb, k0, kc, j0, nc, tmp.data());
      for (int i0 = 0; i0 < M; i0 += kMc) {
        const int mc = std::min(kMc, M - i0);
        pack_a(apack.data(), A, lda, ta, i0, mc, k0, kc, tmp.data());
        for (int q0 = 0; q0 < nc; q0 += kNr) {
          const int cols = std::min(kNr, nc - q0), width = (cols + 15) / 16 * 16;
          const uint32_t* bp = bpack.data() + static_cast<size_t>(q0) * kc2;
          for (int r0 = 0; r0 < mc; r0 += kMr)
            tile_any<Dot>(C + static_cast<size_t>(i0 + r0) * ldc + j0 + q0, ldc,
                          apack.data() + static_cast<size_t>(r0) * kc2, bp, width, kc2, std::min(kMr, mc - r0), cols,
                          add);
        }
      }
    }
  }
}

}  // namespace
}  // namespace rcac::nn::bf16

#endif
