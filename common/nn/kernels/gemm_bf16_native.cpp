// gemm_bf16_native.cpp — the bf16 matrix product (single-threaded, and on an OpenMP team) on the CPU's own dot
// product and conversions (vdpbf16ps, vcvtne2ps2bf16). Built with -mavx512bf16; gemm_bf16.cpp calls it only after
// bf16::impl() said the CPU runs it. Nothing else may be compiled into this file: every instruction in it may be one
// an older CPU lacks.
#include "common/nn/kernels/gemm_bf16_kernels.h"

#if !defined(__AVX512BF16__)
#error "gemm_bf16_native.cpp must be built with -mavx512bf16"
#endif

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
