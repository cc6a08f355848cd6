// gemm_bf16.cpp — the bf16 matrix product's entry points (gemm, gemm_parallel): the emulated instantiations of
// gemm_bf16_kernels.h and the choice between them and the native ones (gemm_bf16_native.cpp). Never calls a native
// kernel unless the CPU said it has AVX512-BF16.
#include "common/nn/kernels/gemm_bf16.h"

#include <algorithm>
#include <stdexcept>

#include "common/nn/bf16.h"
#include "common/nn/kernels/gemm_bf16_kernels.h"

namespace rcac::nn::bf16 {

#if defined(RCAC_KERNELS_AVX512) && defined(RCAC_BF16_NATIVE_TU)
namespace native {
void gemm(float* C, int ldc, const float* A, int lda, const float* B, int ldb, int M, int N, int K, bool ta, bool tb,
          bool accumulate);
void gemm_parallel(float* C, int ldc, const float* A, int lda, const float* B, int ldb, int M, int N, int K,
                        bool ta, bool tb, bool accumulate);
}  // namespace native
#endif

namespace {
// The degenerate shapes both entry points share; true when nothing is left to multiply.
bool trivial(float* C, int ldc, int M, int N, int K, bool accumulate) {
  if (M <= 0 || N <= 0) return true;
  if (K > 0) return false;
  if (!accumulate)
    for (int i = 0; i < M; ++i) std::fill(C + static_cast<size_t>(i) * ldc, C + static_cast<size_t>(i) * ldc + N, 0.f);
  return true;
}
[[maybe_unused]] Impl counted_impl() {
  const Impl which = impl() == Impl::kEmulated ? Impl::kEmulated : Impl::kNative;
  count_kernel_call(which);
  return which;
}
}  // namespace

void gemm(float* C, int ldc, const float* A, int lda, const float* B, int ldb, int M, int N, int K, bool ta, bool tb,
          bool accumulate) {
  if (trivial(C, ldc, M, N, K, accumulate)) return;
#if defined(RCAC_KERNELS_AVX512)
  [[maybe_unused]] const Impl which = counted_impl();
#if defined(RCAC_BF16_NATIVE_TU)
  if (which == Impl::kNative) return native::gemm(C, ldc, A, lda, B, ldb, M, N, K, ta, tb, accumulate);
#endif
  gemm_core<EmulatedDot>(C, ldc, A, lda, B, ldb, M, N, K, ta, tb, accumulate);
#else
  (void)A, (void)lda, (void)B, (void)ldb, (void)ta, (void)tb;
  throw std::logic_error("bf16::gemm: built without AVX-512");
#endif
}

void gemm_parallel(float* C, int ldc, const float* A, int lda, const float* B, int ldb, int M, int N, int K,
                        bool ta, bool tb, bool accumulate) {
  if (trivial(C, ldc, M, N, K, accumulate)) return;
#if defined(RCAC_KERNELS_AVX512)
  [[maybe_unused]] const Impl which = counted_impl();
#if defined(RCAC_BF16_NATIVE_TU)
  if (which == Impl::kNative)
    return native::gemm_parallel(C, ldc, A, lda, B, ldb, M, N, K, ta, tb, accumulate);
#endif
  gemm_team<EmulatedDot>(C, ldc, A, lda, B, ldb, M, N, K, ta, tb, accumulate);
#else
  (void)A, (void)lda, (void)B, (void)ldb, (void)ta, (void)tb;
  throw std::logic_error("bf16::gemm_parallel: built without AVX-512");
#endif
}

}  // namespace rcac::nn::bf16
