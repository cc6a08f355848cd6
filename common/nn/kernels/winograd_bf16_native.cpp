// winograd_bf16_native.cpp — the bf16 Winograd products on the CPU's own dot product (vdpbf16ps). Compiled for
// AVX512-BF16 (its region, avx512_target.h); winograd_bf16.cpp calls it only after bf16::impl() said the CPU runs
// it. Nothing else may be compiled into this file: every instruction in it may be one an older CPU lacks.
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
#include "common/nn/kernels/winograd_avx512.h"

#if !defined(RCAC_KERNELS_AVX512)
#error "winograd_bf16_native.cpp needs an x86-64 GCC (avx512_target.h)"
#endif
#define RCAC_BF16_NATIVE_CODE 1
RCAC_AVX512_BEGIN
RCAC_BF16_BEGIN
#include "common/nn/kernels/winograd_bf16_kernels.h"

namespace rcac::nn::bf16::native {

void winograd_products(float* M, const uint32_t* V2, size_t v2plane, const uint32_t* U2, int I2, int OB, int ob0,
                       int ob1, int tpad, int t0) {
  bf16::winograd_products<NativeDot>(M, V2, v2plane, U2, I2, OB, ob0, ob1, tpad, t0);
}

}  // namespace rcac::nn::bf16::native

RCAC_REGION_END
RCAC_REGION_END
