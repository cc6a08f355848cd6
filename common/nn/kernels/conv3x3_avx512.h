// conv3x3_avx512.h — AVX-512 direct kernels for the stride-1 3×3 layers (float only), replacing im2col + GEMM:
//   conv3x3_valid  out[o][y][x] = Σ_i Σ_tap K[o][i][tap]·in[i][y+ky][x+kx] (+ bias), packed weights
//   corr3x3_wgrad  dK[a][b][tap] += Σ_{y,x} A[a][y][x]·B[b][y+ky][x+kx]
// Conv forward, conv input-gradient (on zero-padded dY with flipped weights), ConvTranspose forward and its
// input gradient are all conv3x3_valid; both weight gradients are corr3x3_wgrad. Outputs are computed on the
// input's row pitch ("virtual grid") so every tap is one contiguous vector load. Never reads outside its inputs:
// the last vector of a plane is masked. corr3x3_wgrad works on A transposed to [position][plane] (outer products). Deterministic: a fixed summation order.
#pragma once

#include <cstddef>

#include "common/nn/kernels/avx512_target.h"

namespace rcac::nn::avx512 {

// built(): this build holds the kernels (every x86-64 GCC build, whatever its -march: avx512_target.h).
// available(): built, and this CPU runs them (AVX-512 F, BW, DQ, VL and CD; cpuid asked once). Every layer calls a kernel
// here only where available() is true and takes its portable path (im2col + GEMM) otherwise.
#if defined(RCAC_KERNELS_AVX512)
inline constexpr bool built() { return true; }
#else
inline constexpr bool built() { return false; }
#endif
bool available();

inline constexpr int kOutBlock = 8;  // output channels per register block

// Tap t of the kernel from input channel i to output channel o, for w laid out [A][B][3][3]: w[o][i][t], or with
// transpose_flip (the adjoint) w[i][o][8 − t]. Every packing of this folder reads its weights through it.
inline float kernel_tap(const float* w, int B, int o, int i, int t, bool transpose_flip) {
  return transpose_flip ? w[(static_cast<size_t>(i) * B + o) * 9 + (8 - t)]
                        : w[(static_cast<size_t>(o) * B + i) * 9 + t];
}

// Packs w, laid out [A][B][3][3], into K as [ceil(O/8)][I][9][8]. Without flip: O = A, I = B, same taps.
// With transpose_flip: O = B, I = A, taps rotated by 180° (the adjoint of the first form).
void pack_kernel(float* packed, const float* w, int A, int B, bool transpose_flip);
size_t packed_size(int O, int I);

// in: I planes of H×W; out: O planes of (H−2)×(W−2); bias may be null. temp: conv_temp_size(O, H, W) floats of
// the calling thread's own (it holds the map from the virtual grid to the output). Only output-channel blocks
// [block_begin, block_end) (of 8 channels; block_end < 0: all) are computed, so threads can share one image.
// relu: max(0, ·) applied to the output as it is stored. gate (O planes like out, or null): outputs where the
// gate is not positive are stored as 0 (the backward of a ReLU whose output was the gate).
void conv3x3_valid(float* out, const float* in, const float* packed, const float* bias, int I, int H, int W, int O,
                   float* temp, int block_begin = 0, int block_end = -1, bool relu = false,
                   const float* gate = nullptr);
inline int out_blocks(int O) { return (O + kOutBlock - 1) / kOutBlock; }
size_t conv_temp_size(int O, int H, int W);

// A: na planes of OH×OW; B: nb planes of (OH+2)×(OW+2); dK: [na][nb][9], accumulated.
// scratch: wgrad_temp_size(na, OH, OW) floats (A transposed).
void corr3x3_wgrad(float* dK, const float* A, const float* B, int na, int nb, int OH, int OW, float* scratch);
size_t wgrad_temp_size(int na, int OH, int OW);
// at[p][a] = A[a][p] for na planes of P positions, rows padded with zeros to round_up(na, 16) planes
// (P·round_up(na, 16) floats): the weight gradients' layout of A.
void transpose_planes(float* at, const float* A, int na, size_t P);

// Stride 2: the input split into 4 phase planes per channel (even/odd rows × even/odd columns, each
// ceil(H/2)×ceil(W/2)), so that every tap is again one contiguous load. out: O planes of ((H−3)/2+1)².
void to_phases(float* phases, const float* in, int C, int H, int W);
size_t phases_size(int C, int H, int W);
void conv3x3_s2(float* out, const float* phases, const float* packed, const float* bias, int I, int H, int W, int O,
                float* temp, int block_begin = 0, int block_end = -1, bool relu = false);
size_t conv_s2_temp_size(int O, int H, int W);
// dK[a][b][tap] += Σ A[a][y][x]·in_b[2y+ky][2x+kx], with in given as phases (H×W the unsplit size).
void corr3x3_s2_wgrad(float* dK, const float* A, const float* phases, int na, int nb, int H, int W, float* scratch);

// dst: C planes of (H+4)×(W+4) with src (C planes of H×W) in the middle and zeros around it.
void pad2(float* dst, const float* src, int C, int H, int W);

}  // namespace rcac::nn::avx512
