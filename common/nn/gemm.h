// gemm.h — the one matrix-multiply entry point of the NN code: C (M×N, row-major, leading dimension ldc)
// = or += op(A) · op(B) on Eigen's single-threaded kernels. Threads are split by the callers, so results never
// depend on Eigen's own threading. Must never allocate on the heap in the steady state.
#pragma once

#include <Eigen/Core>

namespace rcac::nn {

template <class T>
using RowMat = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
template <class T>
using StridedMap = Eigen::Map<RowMat<T>, Eigen::Unaligned, Eigen::OuterStride<>>;
template <class T>
using CStridedMap = Eigen::Map<const RowMat<T>, Eigen::Unaligned, Eigen::OuterStride<>>;

// op(A) is M×K: A is stored M×K or, with ta, K×M, with row stride lda. op(B) is K×N: B is stored K×N or,
// with tb, N×K, with row stride ldb.
template <class T>
inline void gemm(T* C, int ldc, const T* A, int lda, const T* B, int ldb, int M, int N, int K, bool ta, bool tb,
                 bool accumulate) {
  StridedMap<T> c(C, M, N, Eigen::OuterStride<>(ldc));
  auto run = [&](const auto& a, const auto& b) {
    if (accumulate)
      c.noalias() += a * b;
    else
      c.noalias() = a * b;
  };
  using S = Eigen::OuterStride<>;
  if (!ta && !tb) run(CStridedMap<T>(A, M, K, S(lda)), CStridedMap<T>(B, K, N, S(ldb)));
  if (!ta && tb) run(CStridedMap<T>(A, M, K, S(lda)), CStridedMap<T>(B, N, K, S(ldb)).transpose());
  if (ta && !tb) run(CStridedMap<T>(A, K, M, S(lda)).transpose(), CStridedMap<T>(B, K, N, S(ldb)));
  if (ta && tb) run(CStridedMap<T>(A, K, M, S(lda)).transpose(), CStridedMap<T>(B, N, K, S(ldb)).transpose());
}

// Dense, unstrided convenience form.
template <class T>
inline void gemm(T* C, const T* A, const T* B, int M, int N, int K, bool ta, bool tb, bool accumulate) {
  gemm(C, N, A, ta ? M : K, B, tb ? K : N, M, N, K, ta, tb, accumulate);
}

}  // namespace rcac::nn
