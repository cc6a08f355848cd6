// gemm_bf16_native.cpp — the bf16 matrix product (single-threaded, and on an OpenMP team) on the CPU's own dot
// product and conversions (vdpbf16ps, vcvtne2ps2bf16). Compiled for AVX512-BF16 (its region, avx512_target.h);
// gemm_bf16.cpp calls it only after bf16::impl() said the CPU runs it. Nothing else may be compiled into this file:
// every instruction in it may be one an older CPU lacks.
// The standard and shared headers first, outside the region (avx512_target.h says why); the kernel headers after it,
// so that their templates are compiled with AVX512-BF16.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>
#include <immintrin.h>

#include "common/nn/kernels/avx512_target.h"
#include "common/nn/parallel.h"

#if !defined(RCAC_KERNELS_AVX512)
#error "gemm_bf16_native.cpp needs an x86-64 GCC (avx512_target.h)"
#endif
#define RCAC_BF16_NATIVE_CODE 1
RCAC_AVX512_BEGIN
RCAC_BF16_BEGIN
#include "common/nn/kernels/gemm_bf16_kernels.h"

namespace rcac::nn::bf16::native {

void gemm(float* C, int ldc, const float* A, int lda, const float* B, int ldb, int M, int N, int K, bool ta, bool tb,
          bool accumulate) {
  gemm_core<NativeDot>(C, ldc, A, lda, B, ldb, M, N, K, ta, tb, accumulate);
}
void gemm_parallel(float* C, int ldc, const float* A, int lda, const float* B, int ldb, int M, int N, int K,
                        bool ta, bool tb, bool accumulate) {
  gemm_team<NativeDot>(C, ldc, A, lda, B, ldb, M, N, K, ta, tb, accumulate);
}

}  // namespace rcac::nn::bf16::native

RCAC_REGION_END
RCAC_REGION_END
