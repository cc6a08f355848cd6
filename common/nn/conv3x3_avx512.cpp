// conv3x3_avx512.cpp — the kernels of conv3x3_avx512.h. Register blocking: 8 output channels × 48 pixels
// (24 zmm accumulators) for conv3x3_valid; 4 planes × 3 taps (12 accumulators) for corr3x3_wgrad. Both are
// bound by FMA throughput, not by loads. Built only where the compiler targets AVX-512.
#include "common/nn/conv3x3_avx512.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

namespace rcac::nn::avx512 {

namespace {
inline int round_up(int n, int m) { return (n + m - 1) / m * m; }
}  // namespace

size_t packed_size(int O, int I) { return static_cast<size_t>(round_up(O, kOutBlock)) * I * 9; }
size_t conv_temp_size(int O, int H, int W) {
  const int NV = (H - 3) * W + (W - 2);
  return static_cast<size_t>(round_up(O, kOutBlock)) * round_up(NV, 48);
}
size_t wgrad_temp_size(int na, int OH, int OW) {
  const int NV = (OH - 1) * (OW + 2) + OW;
  return static_cast<size_t>(na) * round_up(NV, 16);
}

void pack_kernel(float* packed, const float* w, int A, int B, bool transpose_flip) {
  const int O = transpose_flip ? B : A, I = transpose_flip ? A : B;
  const int OB = round_up(O, kOutBlock) / kOutBlock;
  std::fill(packed, packed + packed_size(O, I), 0.0f);
  for (int o = 0; o < O; ++o)
    for (int i = 0; i < I; ++i)
      for (int t = 0; t < 9; ++t) {
        const float v = transpose_flip ? w[(static_cast<size_t>(i) * B + o) * 9 + (8 - t)]
                                       : w[(static_cast<size_t>(o) * B + i) * 9 + t];
        packed[((static_cast<size_t>(o / kOutBlock) * I + i) * 9 + t) * kOutBlock + o % kOutBlock] = v;
      }
  (void)OB;
}

void pad2(float* dst, const float* src, int C, int H, int W) {
  const int PW = W + 4, PH = H + 4;
  std::fill(dst, dst + static_cast<size_t>(C) * PH * PW, 0.0f);
  for (int c = 0; c < C; ++c)
    for (int y = 0; y < H; ++y)
      std::memcpy(dst + (static_cast<size_t>(c) * PH + y + 2) * PW + 2, src + (static_cast<size_t>(c) * H + y) * W,
                  sizeof(float) * W);
}

#if defined(__AVX512F__)

namespace {
inline __mmask16 tail_mask(int remaining) {
  return remaining >= 16 ? __mmask16(0xFFFF) : remaining <= 0 ? __mmask16(0) : __mmask16((1u << remaining) - 1);
}
}  // namespace

namespace {
// One register block: 8 output channels × PV·16 pixels of the virtual grid, accumulated over all inputs and taps.
template <int PV>
inline void valid_block(float* temp, int NVpad, const float* in, size_t plane, const float* kb, int I, int p0, int NV,
                        const int* off) {
  __mmask16 m[PV];
#pragma GCC unroll 4
  for (int k = 0; k < PV; ++k) m[k] = tail_mask(NV - p0 - 16 * k);
  __m512 acc[kOutBlock][PV];
#pragma GCC unroll 8
  for (int j = 0; j < kOutBlock; ++j)
#pragma GCC unroll 4
    for (int k = 0; k < PV; ++k) acc[j][k] = _mm512_setzero_ps();
  for (int i = 0; i < I; ++i) {
    const float* base = in + i * plane + p0;
    const float* ki = kb + static_cast<size_t>(i) * 9 * kOutBlock;
#pragma GCC unroll 9
    for (int t = 0; t < 9; ++t) {
      __m512 x[PV];
#pragma GCC unroll 4
      for (int k = 0; k < PV; ++k) x[k] = _mm512_maskz_loadu_ps(m[k], base + off[t] + 16 * k);
      const float* kt = ki + t * kOutBlock;
#pragma GCC unroll 8
      for (int j = 0; j < kOutBlock; ++j) {
        const __m512 wv = _mm512_set1_ps(kt[j]);
#pragma GCC unroll 4
        for (int k = 0; k < PV; ++k) acc[j][k] = _mm512_fmadd_ps(x[k], wv, acc[j][k]);
      }
    }
  }
#pragma GCC unroll 8
  for (int j = 0; j < kOutBlock; ++j)
#pragma GCC unroll 4
    for (int k = 0; k < PV; ++k) _mm512_storeu_ps(temp + static_cast<size_t>(j) * NVpad + p0 + 16 * k, acc[j][k]);
}
}  // namespace

void conv3x3_valid(float* out, const float* in, const float* packed, const float* bias, int I, int H, int W, int O,
                   float* temp, int block_begin, int block_end) {
  constexpr int PV = 3;  // 24 accumulators; 2 and 1 measured no faster (within this machine's noise)
  const int OH = H - 2, OW = W - 2;
  const int NV = (OH - 1) * W + OW;  // last valid output sits at (OH−1)·W + OW − 1 on the virtual grid
  const int NVpad = round_up(NV, 48);
  const size_t plane = static_cast<size_t>(H) * W;
  const int OB = round_up(O, kOutBlock) / kOutBlock;
  int off[9];
  for (int t = 0; t < 9; ++t) off[t] = (t / 3) * W + t % 3;
  if (block_end < 0 || block_end > OB) block_end = OB;
  for (int ob = block_begin; ob < block_end; ++ob) {
    const float* kb = packed + static_cast<size_t>(ob) * I * 9 * kOutBlock;
    float* tb = temp + static_cast<size_t>(ob) * kOutBlock * NVpad;
    for (int p0 = 0; p0 < NV; p0 += 16 * PV) valid_block<PV>(tb, NVpad, in, plane, kb, I, p0, NV, off);
  }
  // Compact the virtual grid (pitch W) into the output planes (pitch OW), adding the bias.
  for (int o = block_begin * kOutBlock; o < std::min(O, block_end * kOutBlock); ++o) {
    const float b = bias ? bias[o] : 0.0f;
    const float* src = temp + static_cast<size_t>(o) * NVpad;
    float* dst = out + static_cast<size_t>(o) * OH * OW;
    for (int y = 0; y < OH; ++y)
      for (int x = 0; x < OW; ++x) dst[y * OW + x] = src[y * W + x] + b;
  }
}

namespace {
// NA planes of A against one plane of B for the three taps of kernel row ky: 3·NA accumulators. Measured
// best-of-15 on 32×32 planes of 37×37: 4 planes × 3 taps 91 GFLOP/s, 2 × 9 taps 60, 8 × 3 taps 62 (spills).
template <int NA>
inline void wgrad_block(float* dK, const float* spread, int NVpad, int NV, const float* row, int nb, int b, int ky) {
  __m512 acc[NA][3];
#pragma GCC unroll 4
  for (int i = 0; i < NA; ++i) acc[i][0] = acc[i][1] = acc[i][2] = _mm512_setzero_ps();
  for (int p0 = 0; p0 < NVpad; p0 += 16) {
    const __mmask16 m = tail_mask(NV - p0);
    const __m512 x0 = _mm512_maskz_loadu_ps(m, row + p0);
    const __m512 x1 = _mm512_maskz_loadu_ps(m, row + p0 + 1);
    const __m512 x2 = _mm512_maskz_loadu_ps(m, row + p0 + 2);
#pragma GCC unroll 4
    for (int i = 0; i < NA; ++i) {
      const __m512 y = _mm512_loadu_ps(spread + static_cast<size_t>(i) * NVpad + p0);
      acc[i][0] = _mm512_fmadd_ps(y, x0, acc[i][0]);
      acc[i][1] = _mm512_fmadd_ps(y, x1, acc[i][1]);
      acc[i][2] = _mm512_fmadd_ps(y, x2, acc[i][2]);
    }
  }
  // Fully unrolled so that acc is never indexed at run time (which would push it out of registers).
#pragma GCC unroll 4
  for (int i = 0; i < NA; ++i) {
    float* k = dK + (static_cast<size_t>(i) * nb + b) * 9 + ky * 3;
    k[0] += _mm512_reduce_add_ps(acc[i][0]);
    k[1] += _mm512_reduce_add_ps(acc[i][1]);
    k[2] += _mm512_reduce_add_ps(acc[i][2]);
  }
}
}  // namespace

void corr3x3_wgrad(float* dK, const float* A, const float* B, int na, int nb, int OH, int OW, float* spread) {
  const int W = OW + 2;
  const int NV = (OH - 1) * W + OW;
  const int NVpad = round_up(NV, 16);
  const size_t bplane = static_cast<size_t>(OH + 2) * W;
  // A on B's row pitch, zero in the two extra columns and the tail, so those lanes add nothing.
  for (int a = 0; a < na; ++a) {
    float* dst = spread + static_cast<size_t>(a) * NVpad;
    std::fill(dst, dst + NVpad, 0.0f);
    for (int y = 0; y < OH; ++y)
      std::memcpy(dst + y * W, A + (static_cast<size_t>(a) * OH + y) * OW, sizeof(float) * OW);
  }
  for (int a0 = 0; a0 < na; a0 += 4) {
    const float* sp = spread + static_cast<size_t>(a0) * NVpad;
    float* dk = dK + static_cast<size_t>(a0) * nb * 9;
    for (int b = 0; b < nb; ++b)
      for (int ky = 0; ky < 3; ++ky) {
        const float* row = B + b * bplane + ky * W;
        if (na - a0 >= 4) {
          wgrad_block<4>(dk, sp, NVpad, NV, row, nb, b, ky);
        } else {
          for (int a = a0; a < na; ++a)
            wgrad_block<1>(dK + static_cast<size_t>(a) * nb * 9, spread + static_cast<size_t>(a) * NVpad, NVpad, NV,
                           row, nb, b, ky);
        }
      }
  }
}

#else

void conv3x3_valid(float*, const float*, const float*, const float*, int, int, int, int, float*, int, int) {
  throw std::logic_error("conv3x3_valid: built without AVX-512");
}
void corr3x3_wgrad(float*, const float*, const float*, int, int, int, int, float*) {
  throw std::logic_error("corr3x3_wgrad: built without AVX-512");
}

#endif

}  // namespace rcac::nn::avx512
