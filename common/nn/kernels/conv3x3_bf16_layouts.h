// conv3x3_bf16_layouts.h — the float-to-bf16 layouts the dot-product conv kernels read (conv3x3_bf16.h): channel
// pairs (optionally zero-padded by 2), A paired along x for the weight gradient, and plain bf16 planes. Written once
// over a family's arithmetic `Dot` (bf16_dot.h) and instantiated twice, as conv3x3_bf16_kernels.h is: emulated in
// conv3x3_bf16.cpp, native in conv3x3_bf16_native.cpp; both give the same bits (bf16_dot.h). AVX-512F only (the
// native unit's region adds AVX512-BF16). Internal linkage only; never reads outside its inputs.
#pragma once

#include "common/nn/kernels/avx512_target.h"

#if defined(RCAC_KERNELS_AVX512)
#include <immintrin.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>

#include "common/nn/kernels/bf16_dot.h"
#include "common/nn/kernels/conv3x3_lanes.h"

RCAC_AVX512_BEGIN

namespace rcac::nn::bf16 {
namespace {

// n positions of two float rows (hi may be null: zeros) as pairs at dst.
template <class Dot>
inline void pair_row(uint32_t* dst, const float* lo, const float* hi, size_t n) {
  size_t p = 0;
  for (; p + 16 <= n; p += 16)
    _mm512_storeu_si512(dst + p,
                        Dot::pair(_mm512_loadu_ps(lo + p), hi ? _mm512_loadu_ps(hi + p) : _mm512_setzero_ps()));
  if (p < n) {
    const __mmask16 m = avx512::tail_mask(static_cast<int>(n - p));
    const __m512 b = hi ? _mm512_maskz_loadu_ps(m, hi + p) : _mm512_setzero_ps();
    _mm512_mask_storeu_epi32(dst + p, m, Dot::pair(_mm512_maskz_loadu_ps(m, lo + p), b));
  }
}

// C float planes of `plane` elements, `stride` apart, as ceil(C/2) paired planes.
template <class Dot>
void to_pairs_core(uint32_t* pairs, const float* src, int C, size_t plane, size_t stride) {
  for (int c2 = 0; c2 < (C + 1) / 2; ++c2)
    pair_row<Dot>(pairs + c2 * plane, src + 2 * c2 * stride,
                  2 * c2 + 1 < C ? src + (2 * c2 + 1) * stride : nullptr, plane);
}

// src (C planes of H×W) zero-padded by 2 on every side, as paired planes of (H+4)×(W+4). Only the border is zeroed:
// the interior is written once.
template <class Dot>
void pad2_pairs_core(uint32_t* pairs, const float* src, int C, int H, int W) {
  const size_t PW = W + 4, PH = H + 4;
  for (int c2 = 0; c2 < (C + 1) / 2; ++c2) {
    uint32_t* plane = pairs + c2 * PH * PW;
    const float* lo = src + static_cast<size_t>(2 * c2) * H * W;
    const float* hi = 2 * c2 + 1 < C ? lo + static_cast<size_t>(H) * W : nullptr;
    std::fill(plane, plane + 2 * PW + 2, 0u);  // rows 0, 1 and row 2's left border
    for (int y = 0; y < H; ++y) {
      uint32_t* row = plane + (y + 2) * PW;
      pair_row<Dot>(row + 2, lo + static_cast<size_t>(y) * W, hi ? hi + static_cast<size_t>(y) * W : nullptr, W);
      std::fill(row + W + 2, row + PW + 2, 0u);  // this row's right border and the next row's left one
    }
    std::fill(plane + (H + 2) * PW + 2, plane + PH * PW, 0u);  // the rest of row H+2, and row H+3
  }
}

// at[p][plane] (na planes, transposed by avx512::transpose_planes, na rounded up to 16) as at2[y][xp][plane] pairs
// of positions (y, 2xp), (y, 2xp+1) — 0 past a row's end — in place (an entry never overwrites one still to be
// read: q ≤ p).
template <class Dot>
void pair_transposed_core(float* at, int na, int OH, int OW) {
  const int na_pad = (na + 15) / 16 * 16, XP = (OW + 1) / 2;
  auto* at2 = reinterpret_cast<uint32_t*>(at);
  for (int y = 0; y < OH; ++y)
    for (int xp = 0; xp < XP; ++xp) {
      const float* lo = at + (static_cast<size_t>(y) * OW + 2 * xp) * na_pad;
      const bool has_hi = 2 * xp + 1 < OW;
      for (int a0 = 0; a0 < na_pad; a0 += 16) {
        const __m512 a = _mm512_loadu_ps(lo + a0);
        const __m512 b = has_hi ? _mm512_loadu_ps(lo + na_pad + a0) : _mm512_setzero_ps();
        _mm512_storeu_si512(at2 + (static_cast<size_t>(y) * XP + xp) * na_pad + a0, Dot::pair(a, b));
      }
    }
}

// n floats as bf16 values, then 4 zeros (the weight gradient's last pair may read one past a plane's end).
template <class Dot>
void to_b16_core(uint16_t* d, const float* src, size_t n) {
  size_t i = 0;
  for (; i + 16 <= n; i += 16)
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(d + i), Dot::half(_mm512_loadu_ps(src + i)));
  if (i < n) {
    const __mmask16 m = avx512::tail_mask(static_cast<int>(n - i));
    // widened back to 32-bit lanes for AVX-512F's masked narrowing store (a masked 16-bit store needs BW and VL)
    _mm512_mask_cvtepi32_storeu_epi16(d + i, m, _mm512_cvtepu16_epi32(Dot::half(_mm512_maskz_loadu_ps(m, src + i))));
  }
  std::fill(d + n, d + n + 4, uint16_t{0});
}

}  // namespace
}  // namespace rcac::nn::bf16

RCAC_REGION_END
#endif
