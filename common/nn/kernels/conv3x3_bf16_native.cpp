// conv3x3_bf16_native.cpp — the bf16 kernels and layouts on the CPU's own dot product and conversions (vdpbf16ps,
// vcvtne2ps2bf16). Compiled for AVX512-BF16 (its region, avx512_target.h) where the compiler has it;
// conv3x3_bf16.cpp calls these only after bf16::impl() said the CPU runs them. Nothing else may be compiled into
// this file: every instruction in it may be one an older CPU lacks.
// The standard and shared headers first, outside the region (avx512_target.h says why); the kernel headers after it,
// so that their templates are compiled with AVX512-BF16.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>
#include <immintrin.h>

#include "common/nn/kernels/avx512_target.h"
#include "common/nn/kernels/conv3x3_avx512.h"

#if !defined(RCAC_KERNELS_AVX512)
#error "conv3x3_bf16_native.cpp needs an x86-64 GCC (avx512_target.h)"
#endif
#define RCAC_BF16_NATIVE_CODE 1
RCAC_AVX512_BEGIN
RCAC_BF16_BEGIN
#include "common/nn/kernels/conv3x3_bf16_kernels.h"
#include "common/nn/kernels/conv3x3_bf16_layouts.h"

namespace rcac::nn::bf16::native {

void valid(float* out, const uint32_t* in, size_t chan_stride, const int* off, int pitch, int OH, int OW,
           const uint32_t* packed, const float* bias, int I2, int O, float* temp, int block_begin, int block_end,
           bool relu, const float* gate) {
  valid_core<NativeDot>(out, in, chan_stride, off, pitch, OH, OW, packed, bias, I2, O, temp, block_begin, block_end,
                        relu, gate);
}

void wgrad(float* dK, const uint32_t* at2, int na, const uint16_t* B, int nb, int OH, int XP, size_t bplane, int W,
           const int* off) {
  wgrad_core<NativeDot>(dK, at2, na, B, nb, OH, XP, bplane, W, off);
}

void to_pairs(uint32_t* pairs, const float* src, int C, size_t plane, size_t stride) {
  to_pairs_core<NativeDot>(pairs, src, C, plane, stride);
}
void pad2_pairs(uint32_t* pairs, const float* src, int C, int H, int W) {
  pad2_pairs_core<NativeDot>(pairs, src, C, H, W);
}
void pair_transposed(float* at, int na, int OH, int OW) { pair_transposed_core<NativeDot>(at, na, OH, OW); }
void to_b16(uint16_t* d, const float* src, size_t n) { to_b16_core<NativeDot>(d, src, n); }

}  // namespace rcac::nn::bf16::native

RCAC_REGION_END
RCAC_REGION_END
