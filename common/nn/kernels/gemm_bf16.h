// gemm_bf16.h — the bf16 form of gemm.h's matrix product, for the Linear layers and the strided deconvolution of
// a bf16 learner: C (M×N, row stride ldc) = or += op(A) · op(B) with both operands rounded to bf16 (bf16.h: to
// nearest, ties to even) and every sum in float. Runs on the CPU's vdpbf16ps where bf16::impl() is native or AMX
// (every AMX CPU has AVX512-BF16), emulated with AVX-512F FMAs otherwise — the same products in the same order.
// gemm() is single-threaded (callers split the work, as with gemm.h); gemm_parallel() splits the work itself.
// Callers keep only float tensors.
#pragma once

#include <type_traits>

#include "common/nn/kernels/gemm.h"

namespace rcac::nn::bf16 {

// As gemm() of gemm.h: op(A) is M×K (A stored M×K, or K×M with ta; row stride lda), op(B) is K×N (K×N, or N×K with
// tb; row stride ldb).
void gemm(float* C, int ldc, const float* A, int lda, const float* B, int ldb, int M, int N, int K, bool ta, bool tb,
          bool accumulate);

// The same product on all the NN threads (parallel.h) at once, from outside a parallel region (it opens its own): a
// wide op(B) split by columns (each thread rounds and packs only its own), unless op(B) is transposed (tb) and K ≤ M;
// otherwise — and for a narrow op(B) — by C's rows. The same bits as gemm().
void gemm_parallel(float* C, int ldc, const float* A, int lda, const float* B, int ldb, int M, int N, int K, bool ta,
                   bool tb, bool accumulate);

// Dense, unstrided form.
inline void gemm(float* C, const float* A, const float* B, int M, int N, int K, bool ta, bool tb, bool accumulate) {
  gemm(C, N, A, ta ? M : K, B, tb ? K : N, M, N, K, ta, tb, accumulate);
}

}  // namespace rcac::nn::bf16

namespace rcac::nn {

// The layers' one switch between the two products: gemm.h's gemm(), or for a float layer with bf16 set the bf16
// one (same arguments; double layers are never rounded).
template <class T>
inline void gemm_as(bool bf16, T* C, int ldc, const T* A, int lda, const T* B, int ldb, int M, int N, int K, bool ta,
                    bool tb, bool accumulate) {
  if constexpr (std::is_same_v<T, float>) {
    if (bf16) return bf16::gemm(C, ldc, A, lda, B, ldb, M, N, K, ta, tb, accumulate);
  }
  gemm(C, ldc, A, lda, B, ldb, M, N, K, ta, tb, accumulate);
}
template <class T>
inline void gemm_as(bool bf16, T* C, const T* A, const T* B, int M, int N, int K, bool ta, bool tb, bool accumulate) {
  gemm_as(bf16, C, N, A, ta ? M : K, B, tb ? K : N, M, N, K, ta, tb, accumulate);
}

}  // namespace rcac::nn
