// conv3x3_avx512.cpp — the kernels of conv3x3_avx512.h. Register blocking: 8 output channels × 48 pixels
// (24 zmm accumulators) for conv3x3_valid; 4 planes × 3 taps (12 accumulators) for corr3x3_wgrad. Both are
// bound by FMA throughput, not by loads. The kernels sit in an AVX-512 region (avx512_target.h); the sizes, the
// packing, pad2 and available() above it are on the build's baseline.
#include "common/nn/kernels/conv3x3_avx512.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "common/nn/kernels/avx512_target.h"
#include "common/nn/kernels/conv3x3_lanes.h"

namespace rcac::nn::avx512 {

namespace {
inline int round_up(int n, int m) { return (n + m - 1) / m * m; }
}  // namespace

bool available() {
#if defined(RCAC_KERNELS_AVX512)
  static const bool yes = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
                          __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl") &&
                          __builtin_cpu_supports("avx512cd");
  return yes;
#else
  return false;
#endif
}

size_t packed_size(int O, int I) { return static_cast<size_t>(round_up(O, kOutBlock)) * I * 9; }
// The lane map of valid_core: one 8-byte entry per 16 positions of the virtual grid (2 floats each).
size_t conv_temp_size(int O, int H, int W) {
  const int NV = (H - 3) * W + (W - 2);
  return static_cast<size_t>(round_up(NV, 48) / 16) * 2;
}
size_t wgrad_temp_size(int na, int OH, int OW) { return static_cast<size_t>(OH) * OW * round_up(na, 16); }
size_t phases_size(int C, int H, int W) { return static_cast<size_t>(C) * 4 * ((H + 1) / 2) * ((W + 1) / 2); }
size_t conv_s2_temp_size(int O, int H, int W) {
  const int OH = (H - 3) / 2 + 1, OW = (W - 3) / 2 + 1, PW = (W + 1) / 2;
  return static_cast<size_t>(round_up((OH - 1) * PW + OW, 48) / 16) * 2;
}

void pack_kernel(float* packed, const float* w, int A, int B, bool transpose_flip) {
  const int O = transpose_flip ? B : A, I = transpose_flip ? A : B;
  const int OB = round_up(O, kOutBlock) / kOutBlock;
  std::fill(packed, packed + packed_size(O, I), 0.0f);
  for (int o = 0; o < O; ++o)
    for (int i = 0; i < I; ++i)
      for (int t = 0; t < 9; ++t) {
        const float v = kernel_tap(w, B, o, i, t, transpose_flip);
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

#if defined(RCAC_KERNELS_AVX512)
RCAC_AVX512_BEGIN

namespace {
// One register block: 8 output channels × PV·16 pixels of the virtual grid, accumulated over all inputs and taps.
template <int PV>
inline void valid_block(float* out, size_t out_plane, const float* bias, bool relu, const float* gate, int o0, int o_end,
                        const LaneMap* lanes, const float* in, size_t plane, const float* kb, int I, int p0, int NV,
                        const int* off) {  // plane: the stride between input channels; off: each tap's offset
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
  // Straight into the dense output: compress each vector's valid lanes (they are consecutive outputs), + bias.
  store_block(out, out_plane, bias, relu, gate, o0, o_end, lanes + p0 / 16, acc);
}
}  // namespace

namespace {
// The valid-correlation driver over any tap layout: output (y, x) on a virtual grid of row pitch `pitch`, input
// channel i at in + i·chan_stride, tap t at offset off[t] from the output position.
void valid_core(float* out, const float* in, size_t chan_stride, const int* off, int pitch, int OH, int OW,
                const float* packed, const float* bias, int I, int O, float* temp, int block_begin, int block_end,
                bool relu, const float* gate) {
  constexpr int PV = 3;  // 24 accumulators; 2 and 1 measured no faster (within this machine's noise)
  const int NV = (OH - 1) * pitch + OW;  // last valid output sits at (OH−1)·pitch + OW − 1 on the virtual grid
  const int NVpad = round_up(NV, 16 * PV);
  const int OB = round_up(O, kOutBlock) / kOutBlock;
  if (block_end < 0 || block_end > OB) block_end = OB;
  // temp holds the lane map: one entry per 16 positions of the virtual grid.
  auto* lanes = reinterpret_cast<LaneMap*>(temp);
  build_lane_map(lanes, NV, NVpad, pitch, OW);
  const size_t out_plane = static_cast<size_t>(OH) * OW;
  for (int ob = block_begin; ob < block_end; ++ob) {
    const float* kb = packed + static_cast<size_t>(ob) * I * 9 * kOutBlock;
    for (int p0 = 0; p0 < NV; p0 += 16 * PV)
      valid_block<PV>(out, out_plane, bias, relu, gate, ob * kOutBlock, O, lanes, in, chan_stride, kb, I, p0, NV, off);
  }
}

}  // namespace

void conv3x3_valid(float* out, const float* in, const float* packed, const float* bias, int I, int H, int W, int O,
                   float* temp, int block_begin, int block_end, bool relu, const float* gate) {
  int off[9];
  for (int t = 0; t < 9; ++t) off[t] = (t / 3) * W + t % 3;
  valid_core(out, in, static_cast<size_t>(H) * W, off, W, H - 2, W - 2, packed, bias, I, O, temp, block_begin,
             block_end, relu, gate);
}

void to_phases(float* phases, const float* in, int C, int H, int W) {
  const int PH = (H + 1) / 2, PW = (W + 1) / 2;
  const size_t plane = static_cast<size_t>(PH) * PW;
  // An odd H or W leaves the last row or column of some phase planes without a source: those stay zero.
  if ((H | W) & 1) std::fill(phases, phases + static_cast<size_t>(C) * 4 * plane, 0.0f);
  // 32 floats of a row (two vectors) split into their 16 even and 16 odd columns by two permutes.
  const __m512i even_idx = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
  const __m512i odd_idx = _mm512_add_epi32(even_idx, _mm512_set1_epi32(1));
  for (int c = 0; c < C; ++c)
    for (int y = 0; y < H; ++y) {
      const float* row = in + (static_cast<size_t>(c) * H + y) * W;
      float* even = phases + (static_cast<size_t>(c) * 4 + (y & 1) * 2) * plane + static_cast<size_t>(y >> 1) * PW;
      float* odd = even + plane;
      int x = 0;
      for (; x + 32 <= W; x += 32) {
        const __m512 a = _mm512_loadu_ps(row + x), b = _mm512_loadu_ps(row + x + 16);
        _mm512_storeu_ps(even + x / 2, _mm512_permutex2var_ps(a, even_idx, b));
        _mm512_storeu_ps(odd + x / 2, _mm512_permutex2var_ps(a, odd_idx, b));
      }
      if (x < W) {
        const int r = W - x;
        const __m512 a = _mm512_maskz_loadu_ps(tail_mask(r), row + x);
        const __m512 b = _mm512_maskz_loadu_ps(tail_mask(r - 16), row + x + 16);
        _mm512_mask_storeu_ps(even + x / 2, tail_mask((r + 1) / 2), _mm512_permutex2var_ps(a, even_idx, b));
        _mm512_mask_storeu_ps(odd + x / 2, tail_mask(r / 2), _mm512_permutex2var_ps(a, odd_idx, b));
      }
    }
}

void conv3x3_s2(float* out, const float* phases, const float* packed, const float* bias, int I, int H, int W, int O,
                float* temp, int block_begin, int block_end, bool relu) {
  const int PH = (H + 1) / 2, PW = (W + 1) / 2;
  int off[9];
  phase_offsets(off, PH, PW);
  valid_core(out, phases, static_cast<size_t>(4) * PH * PW, off, PW, (H - 3) / 2 + 1, (W - 3) / 2 + 1, packed, bias,
             I, O, temp, block_begin, block_end, relu, nullptr);
}

namespace {
// Outer-product form of the weight gradient: for each output position p, the A values of 16·NAV planes (one
// vector per 16, from A transposed to [p][plane]) times one broadcast B value per tap. 9·NAV accumulators, no
// horizontal sums, no misaligned vector loads. Measured against the 4-planes × 3-taps row form (dot products over
// the virtual grid) in conv2d_backward, best of 8, batch 128, 32→32 at 39×39, 2 threads: dW 15.8 ms against
// 22.8 ms, dW + dX 31.4 ms against 38.7 ms (three alternating runs).
template <int NAV>
void wgrad_outer(float* dK, const float* at, int na_pad, int a0, int na_blk, const float* B, int nb, int OH, int OW,
                 size_t bplane, int W, const int* off) {  // bplane: B's channel stride; W: B's row pitch
  __mmask16 mask[NAV];
  for (int v = 0; v < NAV; ++v) mask[v] = tail_mask(na_blk - 16 * v);
  alignas(64) float tmp[9][NAV * 16];
  for (int b = 0; b < nb; ++b) {
    const float* bp = B + b * bplane;
    __m512 acc[9][NAV];
#pragma GCC unroll 9
    for (int t = 0; t < 9; ++t)
#pragma GCC unroll 2
      for (int v = 0; v < NAV; ++v) acc[t][v] = _mm512_setzero_ps();
    for (int y = 0; y < OH; ++y) {
      const float* arow = at + static_cast<size_t>(y) * OW * na_pad + a0;
      const float* brow = bp + static_cast<size_t>(y) * W;
      for (int x = 0; x < OW; ++x) {
        __m512 av[NAV];
#pragma GCC unroll 2
        for (int v = 0; v < NAV; ++v) av[v] = _mm512_maskz_loadu_ps(mask[v], arow + static_cast<size_t>(x) * na_pad + 16 * v);
        const float* bq = brow + x;
#pragma GCC unroll 9
        for (int t = 0; t < 9; ++t) {
          const __m512 bv = _mm512_set1_ps(bq[off[t]]);
#pragma GCC unroll 2
          for (int v = 0; v < NAV; ++v) acc[t][v] = _mm512_fmadd_ps(av[v], bv, acc[t][v]);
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
}  // namespace


void transpose_planes(float* at, const float* A, int na, size_t P) {
  const int na_pad = round_up(na, 16);
  // A transposed to [p][plane], zero-padded to a multiple of 16 planes: 16×16 blocks through registers.
  for (size_t p0 = 0; p0 < P; p0 += 16) {
    const int np = static_cast<int>(std::min<size_t>(16, P - p0));
    const __mmask16 m = tail_mask(np);
    for (int a0 = 0; a0 < na_pad; a0 += 16) {
      __m512 r[16];
#pragma GCC unroll 16
      for (int k = 0; k < 16; ++k)
        r[k] = a0 + k < na ? _mm512_maskz_loadu_ps(m, A + static_cast<size_t>(a0 + k) * P + p0) : _mm512_setzero_ps();
      transpose16(r);
      for (int k = 0; k < np; ++k) _mm512_storeu_ps(at + (p0 + k) * na_pad + a0, r[k]);
    }
  }
}

namespace {
void wgrad_core(float* dK, const float* A, const float* B, int na, int nb, int OH, int OW, size_t bplane, int W,
                const int* off, float* at) {
  const int na_pad = round_up(na, 16);
  transpose_planes(at, A, na, static_cast<size_t>(OH) * OW);
  for (int a0 = 0; a0 < na; a0 += 32) {
    const int blk = std::min(32, na - a0);
    if (blk > 16)
      wgrad_outer<2>(dK, at, na_pad, a0, blk, B, nb, OH, OW, bplane, W, off);
    else
      wgrad_outer<1>(dK, at, na_pad, a0, blk, B, nb, OH, OW, bplane, W, off);
  }
}
}  // namespace

void corr3x3_wgrad(float* dK, const float* A, const float* B, int na, int nb, int OH, int OW, float* scratch) {
  const int W = OW + 2;
  int off[9];
  for (int t = 0; t < 9; ++t) off[t] = (t / 3) * W + t % 3;
  wgrad_core(dK, A, B, na, nb, OH, OW, static_cast<size_t>(OH + 2) * W, W, off, scratch);
}

void corr3x3_s2_wgrad(float* dK, const float* A, const float* phases, int na, int nb, int H, int W, float* scratch) {
  const int PH = (H + 1) / 2, PW = (W + 1) / 2;
  int off[9];
  phase_offsets(off, PH, PW);
  wgrad_core(dK, A, phases, na, nb, (H - 3) / 2 + 1, (W - 3) / 2 + 1, static_cast<size_t>(4) * PH * PW, PW, off,
             scratch);
}

RCAC_REGION_END
#else

void conv3x3_valid(float*, const float*, const float*, const float*, int, int, int, int, float*, int, int, bool,
                   const float*) {
  throw std::logic_error("conv3x3_valid: built without AVX-512");
}
void corr3x3_wgrad(float*, const float*, const float*, int, int, int, int, float*) {
  throw std::logic_error("corr3x3_wgrad: built without AVX-512");
}
void transpose_planes(float*, const float*, int, size_t) {
  throw std::logic_error("transpose_planes: built without AVX-512");
}
void to_phases(float*, const float*, int, int, int) { throw std::logic_error("to_phases: built without AVX-512"); }
void conv3x3_s2(float*, const float*, const float*, const float*, int, int, int, int, float*, int, int, bool) {
  throw std::logic_error("conv3x3_s2: built without AVX-512");
}
void corr3x3_s2_wgrad(float*, const float*, const float*, int, int, int, int, float*) {
  throw std::logic_error("corr3x3_s2_wgrad: built without AVX-512");
}

#endif

}  // namespace rcac::nn::avx512
