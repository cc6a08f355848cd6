// conv3x3_lanes.h — what the fp32 and bf16 direct 3×3 kernels share (internal to common/nn, AVX-512F only): the
// tail masks, the lane map from the "virtual grid" (outputs computed on the input's row pitch) to the dense output,
// and the epilogue that adds the bias, applies ReLU or a ReLU gate and compress-stores a register block.
// Everything here has internal linkage: it is compiled into translation units built with different target flags
// and must never be merged across them.
#pragma once

#include "common/nn/kernels/avx512_target.h"

#if defined(RCAC_KERNELS_AVX512)
#include <immintrin.h>

#include <cstddef>

RCAC_AVX512_BEGIN

namespace rcac::nn::avx512 {
namespace {

inline __mmask16 tail_mask(int remaining) {
  return remaining >= 16 ? __mmask16(0xFFFF) : remaining <= 0 ? __mmask16(0) : __mmask16((1u << remaining) - 1);
}

// Where one 16-lane vector of the virtual grid lands in the dense output: the lanes that are real outputs (not a
// row's spare columns, not past the end) and the output index of the first of them.
struct LaneMap {
  __mmask16 valid;
  __mmask16 dense;  // the same number of lanes, packed to the bottom: (1 << popcount(valid)) − 1
  int first_out;
};
static_assert(sizeof(LaneMap) == 2 * sizeof(float), "conv_temp_size counts two floats per entry");

// Fills lanes[0, NVpad/16) for a virtual grid of NV positions with row pitch `pitch`, OW real outputs per row.
inline void build_lane_map(LaneMap* lanes, int NV, int NVpad, int pitch, int OW) {
  for (int v = 0; v < NVpad / 16; ++v) {
    unsigned mask = 0;
    int first = -1;
    for (int l = 0; l < 16; ++l) {
      const int p = v * 16 + l, x = p % pitch;
      if (p < NV && x < OW) {
        mask |= 1u << l;
        if (first < 0) first = (p / pitch) * OW + x;
      }
    }
    lanes[v] = {static_cast<__mmask16>(mask), static_cast<__mmask16>((1u << __builtin_popcount(mask)) - 1),
                first < 0 ? 0 : first};
  }
}

// Stores one vector v of output plane `oj` (16 positions of the virtual grid, mapped by lm) into the dense plane:
// + bias, ReLU (relu), the gate (keep only where the dense gate plane `gj`, read the same way, is positive: a
// ReLU's backward), then the valid lanes stored (they are consecutive outputs). Compress and expand run on registers
// with a dense masked store / load: their memory forms are microcoded and several times slower on Intel cores.
inline void store_vector(float* oj, __m512 v, LaneMap lm, float bias, bool relu, const float* gj) {
  if (!lm.valid) return;
  v = _mm512_add_ps(v, _mm512_set1_ps(bias));
  if (relu) v = _mm512_max_ps(v, _mm512_setzero_ps());
  if (gj) {
    const __m512 gv = _mm512_maskz_expand_ps(lm.valid, _mm512_maskz_loadu_ps(lm.dense, gj + lm.first_out));
    v = _mm512_maskz_mov_ps(_mm512_cmp_ps_mask(gv, _mm512_setzero_ps(), _CMP_GT_OQ), v);
  }
  _mm512_mask_storeu_ps(oj + lm.first_out, lm.dense, _mm512_maskz_compress_ps(lm.valid, v));
}

// Stores acc[j][k] (output channel o0 + j, vectors k of the virtual grid from lm) with store_vector.
template <int OB, int PV>
inline void store_block(float* out, size_t out_plane, const float* bias, bool relu, const float* gate, int o0,
                        int o_end, const LaneMap* lm, __m512 (&acc)[OB][PV]) {
#pragma GCC unroll 8
  for (int j = 0; j < OB; ++j) {
    if (o0 + j >= o_end) break;
    const size_t at = static_cast<size_t>(o0 + j) * out_plane;
#pragma GCC unroll 4
    for (int k = 0; k < PV; ++k)
      store_vector(out + at, acc[j][k], lm[k], bias ? bias[o0 + j] : 0.0f, relu, gate ? gate + at : nullptr);
  }
}

// r[k][l] ← r[l][k]: unpack pairs, then 2×2 blocks of pairs, then 128- and 256-bit lanes.
inline void transpose16(__m512 r[16]) {
  __m512 t[16];
#pragma GCC unroll 8
  for (int i = 0; i < 8; ++i) {
    t[2 * i] = _mm512_unpacklo_ps(r[2 * i], r[2 * i + 1]);
    t[2 * i + 1] = _mm512_unpackhi_ps(r[2 * i], r[2 * i + 1]);
  }
#pragma GCC unroll 4
  for (int i = 0; i < 4; ++i) {
    r[4 * i + 0] = _mm512_shuffle_ps(t[4 * i + 0], t[4 * i + 2], _MM_SHUFFLE(1, 0, 1, 0));
    r[4 * i + 1] = _mm512_shuffle_ps(t[4 * i + 0], t[4 * i + 2], _MM_SHUFFLE(3, 2, 3, 2));
    r[4 * i + 2] = _mm512_shuffle_ps(t[4 * i + 1], t[4 * i + 3], _MM_SHUFFLE(1, 0, 1, 0));
    r[4 * i + 3] = _mm512_shuffle_ps(t[4 * i + 1], t[4 * i + 3], _MM_SHUFFLE(3, 2, 3, 2));
  }
#pragma GCC unroll 2
  for (int i = 0; i < 2; ++i)
#pragma GCC unroll 4
    for (int j = 0; j < 4; ++j) {
      t[8 * i + j] = _mm512_shuffle_f32x4(r[8 * i + j], r[8 * i + 4 + j], 0x88);
      t[8 * i + 4 + j] = _mm512_shuffle_f32x4(r[8 * i + j], r[8 * i + 4 + j], 0xdd);
    }
#pragma GCC unroll 8
  for (int j = 0; j < 8; ++j) {
    r[j] = _mm512_shuffle_f32x4(t[j], t[8 + j], 0x88);
    r[8 + j] = _mm512_shuffle_f32x4(t[j], t[8 + j], 0xdd);
  }
}

// The offsets of the 9 taps on phase planes (stride 2): tap (ky, kx) reads phase (ky & 1, kx & 1) at
// (y + ky/2, x + kx/2); each phase plane is PH×PW.
inline void phase_offsets(int* off, int PH, int PW) {
  for (int t = 0; t < 9; ++t) {
    const int ky = t / 3, kx = t % 3;
    off[t] = ((ky & 1) * 2 + (kx & 1)) * PH * PW + (ky >> 1) * PW + (kx >> 1);
  }
}

}  // namespace
}  // namespace rcac::nn::avx512

RCAC_REGION_END
#endif
