// conv3x3_bf16_kernels.h — the bodies of the bf16 direct kernels (conv3x3_bf16.h), written once over the dot
// product `Dot` and instantiated twice: with the CPU's vdpbf16ps (conv3x3_bf16_native.cpp, in
// its BF16 region) and with AVX-512F FMAs on the widened halves (conv3x3_bf16.cpp). Internal linkage only: the two
// translation units are built with different target flags and their copies must never be merged. Register
// blocking as the fp32 kernels: 8 output channels × 48 positions (24 accumulators) for the valid correlation;
// 9 taps × 16·NAV planes for the weight gradient.
#pragma once

#include "common/nn/kernels/avx512_target.h"

#if defined(RCAC_KERNELS_AVX512)
#include <immintrin.h>

#include <algorithm>
#include <cstdint>
#include <cstring>

#include "common/nn/kernels/bf16_dot.h"
#include "common/nn/kernels/conv3x3_avx512.h"
#include "common/nn/kernels/conv3x3_lanes.h"

RCAC_AVX512_BEGIN

namespace rcac::nn::bf16 {
namespace {

inline int round_up(int n, int m) { return (n + m - 1) / m * m; }
inline uint32_t load_u32(const uint16_t* p) {
  uint32_t v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

constexpr int kOB = avx512::kOutBlock;

template <class Dot, int PV>
inline void valid_block(float* out, size_t out_plane, const float* bias, bool relu, const float* gate, int o0,
                        int o_end, const avx512::LaneMap* lanes, const uint32_t* in, size_t plane, const uint32_t* kb,
                        int I2, int p0, int NV, const int* off) {
  __mmask16 m[PV];
#pragma GCC unroll 4
  for (int k = 0; k < PV; ++k) m[k] = avx512::tail_mask(NV - p0 - 16 * k);
  __m512 acc[kOB][PV];
#pragma GCC unroll 8
  for (int j = 0; j < kOB; ++j)
#pragma GCC unroll 4
    for (int k = 0; k < PV; ++k) acc[j][k] = _mm512_setzero_ps();
  for (int i = 0; i < I2; ++i) {
    const uint32_t* base = in + i * plane + p0;
    const uint32_t* ki = kb + static_cast<size_t>(i) * 9 * kOB;
#pragma GCC unroll 9
    for (int t = 0; t < 9; ++t) {
      __m512i x[PV];
#pragma GCC unroll 4
      for (int k = 0; k < PV; ++k) x[k] = _mm512_maskz_loadu_epi32(m[k], base + off[t] + 16 * k);
      const uint32_t* kt = ki + t * kOB;
#pragma GCC unroll 8
      for (int j = 0; j < kOB; ++j) {
        const __m512i wv = _mm512_set1_epi32(static_cast<int>(kt[j]));
#pragma GCC unroll 4
        for (int k = 0; k < PV; ++k) acc[j][k] = Dot::dp(acc[j][k], x[k], wv);
      }
    }
  }
  avx512::store_block(out, out_plane, bias, relu, gate, o0, o_end, lanes + p0 / 16, acc);
}

// The valid correlation over any tap layout (as valid_core of conv3x3_avx512.cpp) on channel pairs: pair i2 at
// in + i2·chan_stride, tap t at off[t] from the output position on a virtual grid of row pitch `pitch`.
template <class Dot>
void valid_core(float* out, const uint32_t* in, size_t chan_stride, const int* off, int pitch, int OH, int OW,
                const uint32_t* packed, const float* bias, int I2, int O, float* temp, int block_begin, int block_end,
                bool relu, const float* gate) {
  constexpr int PV = 3;
  const int NV = (OH - 1) * pitch + OW;
  const int NVpad = round_up(NV, 16 * PV);
  const int OB = round_up(O, kOB) / kOB;
  if (block_end < 0 || block_end > OB) block_end = OB;
  auto* lanes = reinterpret_cast<avx512::LaneMap*>(temp);
  avx512::build_lane_map(lanes, NV, NVpad, pitch, OW);
  const size_t out_plane = static_cast<size_t>(OH) * OW;
  for (int ob = block_begin; ob < block_end; ++ob) {
    const uint32_t* kb = packed + static_cast<size_t>(ob) * I2 * 9 * kOB;
    for (int p0 = 0; p0 < NV; p0 += 16 * PV)
      valid_block<Dot, PV>(out, out_plane, bias, relu, gate, ob * kOB, O, lanes, in, chan_stride, kb, I2, p0, NV, off);
  }
}

// dK[a0 + i][b][t] += Σ_{y, xp} at2[y][xp][a0 + i] · (B_b at 2xp + off[t], 2xp + 1 + off[t]) for i < na_blk:
// at2 holds A's values at positions (y, 2xp) and (y, 2xp+1) of each plane as one pair (0 past the row's end).
template <class Dot, int NAV>
void wgrad_outer(float* dK, const uint32_t* at2, int na_pad, int a0, int na_blk, const uint16_t* B, int nb, int OH,
                 int XP, size_t bplane, int W, const int* off) {
  __mmask16 mask[NAV];
  for (int v = 0; v < NAV; ++v) mask[v] = avx512::tail_mask(na_blk - 16 * v);
  alignas(64) float tmp[9][NAV * 16];
  for (int b = 0; b < nb; ++b) {
    const uint16_t* bp = B + b * bplane;
    __m512 acc[9][NAV];
#pragma GCC unroll 9
    for (int t = 0; t < 9; ++t)
#pragma GCC unroll 2
      for (int v = 0; v < NAV; ++v) acc[t][v] = _mm512_setzero_ps();
    for (int y = 0; y < OH; ++y) {
      const uint32_t* arow = at2 + static_cast<size_t>(y) * XP * na_pad + a0;
      const uint16_t* brow = bp + static_cast<size_t>(y) * W;
      for (int xp = 0; xp < XP; ++xp) {
        __m512i av[NAV];
#pragma GCC unroll 2
        for (int v = 0; v < NAV; ++v)
          av[v] = _mm512_maskz_loadu_epi32(mask[v], arow + static_cast<size_t>(xp) * na_pad + 16 * v);
        const uint16_t* bq = brow + 2 * xp;
#pragma GCC unroll 9
        for (int t = 0; t < 9; ++t) {
          const __m512i bv = _mm512_set1_epi32(static_cast<int>(load_u32(bq + off[t])));
#pragma GCC unroll 2
          for (int v = 0; v < NAV; ++v) acc[t][v] = Dot::dp(acc[t][v], av[v], bv);
        }
      }
    }
#pragma GCC unroll 9
    for (int t = 0; t < 9; ++t)
#pragma GCC unroll 2
      for (int v = 0; v < NAV; ++v) _mm512_store_ps(tmp[t] + 16 * v, acc[t][v]);
    for (int i = 0; i < na_blk; ++i) {
      float* k = dK + (static_cast<size_t>(a0 + i) * nb + b) * 9;
      for (int t = 0; t < 9; ++t) k[t] += tmp[t][i];
    }
  }
}

template <class Dot>
void wgrad_core(float* dK, const uint32_t* at2, int na, const uint16_t* B, int nb, int OH, int XP, size_t bplane,
                int W, const int* off) {
  const int na_pad = round_up(na, 16);
  for (int a0 = 0; a0 < na; a0 += 32) {
    const int blk = std::min(32, na - a0);
    if (blk > 16)
      wgrad_outer<Dot, 2>(dK, at2, na_pad, a0, blk, B, nb, OH, XP, bplane, W, off);
    else
      wgrad_outer<Dot, 1>(dK, at2, na_pad, a0, blk, B, nb, OH, XP, bplane, W, off);
  }
}

}  // namespace
}  // namespace rcac::nn::bf16

RCAC_REGION_END
#endif
