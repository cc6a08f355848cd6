// gemm_bf16.cpp — the bf16 matrix product's entry point: the emulated instantiation of gemm_bf16_kernels.h and the
// choice between it and the native one (gemm_bf16_native.cpp). Never calls the native kernel unless the CPU said it
// has AVX512-BF16.
#include "common/nn/kernels/gemm_bf16.h"

#include <algorithm>
#include <stdexcept>

#include "common/nn/bf16.h"
#include "common/nn/kernels/gemm_bf16_kernels.h"

namespace rcac::nn::bf16 {

#if defined(__AVX512F__) && defined(RCAC_BF16_NATIVE_TU)
namespace native {
void gemm(float* C, int ldc, const float* A, int lda, const float* B, int ldb, int M, int N, int K, bool ta, bool tb,
          bool accumulate);
}  // namespace native
#endif

void gemm(float* C, int ldc, const float* A, int lda, const float* B, int ldb, int M, int N, int K, bool ta, bool tb,
          bool accumulate) {
  if (M <= 0 || N <= 0) return;
  if (K <= 0) {
    if (!accumulate)
      for (int i = 0; i < M; ++i) std::fill(C + static_cast<size_t>(i) * ldc, C + static_cast<size_t>(i) * ldc + N, 0.f);
    return;
  }
#if defined(__AVX512F__)
  const Impl which = impl() == Impl::kEmulated ? Impl::kEmulated : Impl::kNative;
  count_kernel_call(which);
#if defined(RCAC_BF16_NATIVE_TU)
  if (which == Impl::kNative) return native::gemm(C, ldc, A, lda, B, ldb, M, N, K, ta, tb, accumulate);
#endif
  gemm_core<EmulatedDot>(C, ldc, A, lda, B, ldb, M, N, K, ta, tb, accumulate);
#else
  (void)C, (void)ldc, (void)A, (void)lda, (void)B, (void)ldb, (void)ta, (void)tb, (void)accumulate;
  throw std::logic_error("bf16::gemm: built without AVX-512");
#endif
}

}  // namespace rcac::nn::bf16
