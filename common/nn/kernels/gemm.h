// gemm.h — the one matrix-multiply entry point of the NN code: C (M×N, row-major, leading dimension ldc)
// = or += op(A) · op(B), on Eigen's single-threaded GEBP kernels. Threads are split by the callers, so results
// never depend on Eigen's own threading. The packing panels live in per-thread buffers that grow once and are
// reused (Eigen's own product expression would take panels over EIGEN_STACK_ALLOCATION_LIMIT from the heap on
// every call), so a steady-state update allocates nothing.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <vector>

namespace rcac::nn {

namespace detail {
// Eigen's blocking descriptor with its panels in this thread's reusable buffers.
template <class T>
class ScratchBlocking : public Eigen::internal::level3_blocking<T, T> {
 public:
  // For a row-major M×N result Eigen runs the transposed (col-major N×M) product: mc spans N, nc spans M.
  ScratchBlocking(Eigen::Index M, Eigen::Index N, Eigen::Index K) {
    this->m_mc = N;
    this->m_nc = M;
    this->m_kc = K;
    Eigen::internal::computeProductBlockingSizes<T, T, 1>(this->m_kc, this->m_mc, this->m_nc, Eigen::Index(1));
    thread_local std::vector<T, Eigen::aligned_allocator<T>> a, b;
    const size_t sa = static_cast<size_t>(this->m_kc * this->m_mc), sb = static_cast<size_t>(this->m_kc * this->m_nc);
    if (a.size() < sa) a.resize(sa);
    if (b.size() < sb) b.resize(sb);
    this->m_blockA = a.data();
    this->m_blockB = b.data();
  }
};

template <class T>
using RowMat = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
template <class T>
using StridedMap = Eigen::Map<RowMat<T>, Eigen::Unaligned, Eigen::OuterStride<>>;
template <class T>
using CStridedMap = Eigen::Map<const RowMat<T>, Eigen::Unaligned, Eigen::OuterStride<>>;

// Matrix-vector shapes (batch-1 inference, a 1-wide output layer) through Eigen's GEMV, which packs nothing.
template <class T>
inline void gemv_like(T* C, int ldc, const T* A, int lda, const T* B, int ldb, int M, int N, int K, bool ta, bool tb) {
  StridedMap<T> c(C, M, N, Eigen::OuterStride<>(ldc));
  using S = Eigen::OuterStride<>;
  if (!ta && !tb) c.noalias() += CStridedMap<T>(A, M, K, S(lda)) * CStridedMap<T>(B, K, N, S(ldb));
  if (!ta && tb) c.noalias() += CStridedMap<T>(A, M, K, S(lda)) * CStridedMap<T>(B, N, K, S(ldb)).transpose();
  if (ta && !tb) c.noalias() += CStridedMap<T>(A, K, M, S(lda)).transpose() * CStridedMap<T>(B, K, N, S(ldb));
  if (ta && tb)
    c.noalias() += CStridedMap<T>(A, K, M, S(lda)).transpose() * CStridedMap<T>(B, N, K, S(ldb)).transpose();
}

template <class T, int LhsOrder, int RhsOrder>
inline void run_gemm(T* C, int ldc, const T* A, int lda, const T* B, int ldb, int M, int N, int K) {
  ScratchBlocking<T> blocking(M, N, K);
  Eigen::internal::general_matrix_matrix_product<Eigen::Index, T, LhsOrder, false, T, RhsOrder, false,
                                                 Eigen::RowMajor, 1>::run(M, N, K, A, lda, B, ldb, C, 1, ldc, T(1),
                                                                          blocking, nullptr);
}
}  // namespace detail

// op(A) is M×K: A is stored M×K or, with ta, K×M, with row stride lda. op(B) is K×N: B is stored K×N or,
// with tb, N×K, with row stride ldb.
template <class T>
inline void gemm(T* C, int ldc, const T* A, int lda, const T* B, int ldb, int M, int N, int K, bool ta, bool tb,
                 bool accumulate) {
  if (M <= 0 || N <= 0) return;
  if (!accumulate)
    for (int i = 0; i < M; ++i) std::fill(C + static_cast<size_t>(i) * ldc, C + static_cast<size_t>(i) * ldc + N, T(0));
  if (K <= 0) return;
  if (M == 1 || N == 1) return detail::gemv_like(C, ldc, A, lda, B, ldb, M, N, K, ta, tb);
  using namespace Eigen;
  if (!ta && !tb) detail::run_gemm<T, RowMajor, RowMajor>(C, ldc, A, lda, B, ldb, M, N, K);
  if (!ta && tb) detail::run_gemm<T, RowMajor, ColMajor>(C, ldc, A, lda, B, ldb, M, N, K);
  if (ta && !tb) detail::run_gemm<T, ColMajor, RowMajor>(C, ldc, A, lda, B, ldb, M, N, K);
  if (ta && tb) detail::run_gemm<T, ColMajor, ColMajor>(C, ldc, A, lda, B, ldb, M, N, K);
}

// Dense, unstrided convenience form.
template <class T>
inline void gemm(T* C, const T* A, const T* B, int M, int N, int K, bool ta, bool tb, bool accumulate) {
  gemm(C, N, A, ta ? M : K, B, tb ? K : N, M, N, K, ta, tb, accumulate);
}

}  // namespace rcac::nn
