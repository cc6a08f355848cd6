// linear.cpp — Linear forward/backward as three GEMMs (gemm.h, or gemm_bf16.h for a bf16 float layer), split across
// OpenMP threads by rows of the output (a bf16 layer's GEMMs split themselves: gemm_parallel).
#include "common/nn/linear.h"

#include <algorithm>
#include <type_traits>

#include "common/nn/kernels/gemm.h"
#include "common/nn/kernels/gemm_bf16.h"
#include "common/nn/parallel.h"

namespace rcac::nn {

namespace {
// out[i][j] += b[j] for every sample i, split by samples.
template <class T>
void add_bias(T* out, const T* b, const LinearShape& s) {
#pragma omp parallel
  {
    const Block r = block_of(s.batch, omp_get_thread_num(), omp_get_num_threads());
    for (int i = r.begin; i < r.end; ++i)
      for (int j = 0; j < s.out; ++j) out[static_cast<size_t>(i) * s.out + j] += b[j];
  }
}

// dW (+)= doutᵀ · in, db += Σ dout, din = dout · W for a bf16 float layer: each product on all threads, a wide op(B)
// (in, then W) split by columns so that no thread packs another's; the same sums, in the same order, as the
// per-thread split below.
void linear_backward_bf16(float* din, float* dw, float* db, const float* dout, const float* in, const float* w,
                          const LinearShape& s) {
  bf16::gemm_parallel(dw, s.in, dout, s.out, in, s.in, s.out, s.in, s.batch, true, false, true);
  if (db) {
#pragma omp parallel
    {
      const Block o = block_of(s.out, omp_get_thread_num(), omp_get_num_threads());
      for (int j = o.begin; j < o.end; ++j) {
        float acc = 0;
        for (int i = 0; i < s.batch; ++i) acc += dout[static_cast<size_t>(i) * s.out + j];
        db[j] += acc;
      }
    }
  }
  if (din) bf16::gemm_parallel(din, s.in, dout, s.out, w, s.in, s.batch, s.in, s.out, false, false, false);
}
}  // namespace

template <class T>
void linear_forward(T* out, const T* in, const T* w, const T* b, const LinearShape& s) {
  if (s.batch < threads()) {  // small batches (batch-1 inference): split the output columns instead of the rows
#pragma omp parallel
    {
      const Block o = block_of(s.out, omp_get_thread_num(), omp_get_num_threads());
      if (o.end > o.begin) {
        gemm_as(s.bf16, out + o.begin, s.out, in, s.in, w + static_cast<size_t>(o.begin) * s.in, s.in, s.batch,
                o.end - o.begin, s.in, false, true, false);
        if (b)
          for (int i = 0; i < s.batch; ++i)
            for (int j = o.begin; j < o.end; ++j) out[static_cast<size_t>(i) * s.out + j] += b[j];
      }
    }
    return;
  }
  if constexpr (std::is_same_v<T, float>) {
    if (s.bf16) {  // each thread packs only its own columns of a wide W
      bf16::gemm_parallel(out, s.out, in, s.in, w, s.in, s.batch, s.out, s.in, false, true, false);
      if (b) add_bias(out, b, s);
      return;
    }
  }
#pragma omp parallel
  {
    const Block r = block_of(s.batch, omp_get_thread_num(), omp_get_num_threads());
    if (r.end > r.begin) {
      const int rows = r.end - r.begin;
      T* o = out + static_cast<size_t>(r.begin) * s.out;
      gemm_as(s.bf16, o, s.out, in + static_cast<size_t>(r.begin) * s.in, s.in, w, s.in, rows, s.out, s.in, false, true,
              false);
      if (b)
        for (int i = 0; i < rows; ++i)
          for (int j = 0; j < s.out; ++j) o[static_cast<size_t>(i) * s.out + j] += b[j];
    }
  }
}

template <class T>
void linear_backward(T* din, T* dw, T* db, const T* dout, const T* in, const T* w, const LinearShape& s) {
  if constexpr (std::is_same_v<T, float>) {
    if (s.bf16) return linear_backward_bf16(din, dw, db, dout, in, w, s);
  }
#pragma omp parallel
  {
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
    // dW[O×I] += doutᵀ[O×B] · in[B×I]: each thread owns a block of W's rows (outputs).
    const Block o = block_of(s.out, t, nt);
    if (o.end > o.begin) {
      // op(A) = (dout[:, o.begin:o.end])ᵀ: stored B×rows with row stride O.
      gemm_as(s.bf16, dw + static_cast<size_t>(o.begin) * s.in, s.in, dout + o.begin, s.out, in, s.in, o.end - o.begin,
              s.in, s.batch, true, false, true);
    }
    if (db)
      for (int j = o.begin; j < o.end; ++j) {
        T acc = 0;
        for (int i = 0; i < s.batch; ++i) acc += dout[static_cast<size_t>(i) * s.out + j];
        db[j] += acc;
      }
    // din[B×I] = dout[B×O] · W[O×I]: each thread owns a block of rows (samples).
    if (din) {
      const Block r = block_of(s.batch, t, nt);
      if (r.end > r.begin)
        gemm_as(s.bf16, din + static_cast<size_t>(r.begin) * s.in, s.in, dout + static_cast<size_t>(r.begin) * s.out,
                s.out, w, s.in, r.end - r.begin, s.in, s.out, false, false, false);
    }
  }
}

template <class T>
void linear_forward_sparse_t(T* out, const T* in, const T* wt, const T* b, int I, int O, T* scratch) {
  int nt_used = 1;
#pragma omp parallel
  {
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
#pragma omp single
    nt_used = nt;
    T* acc = scratch + static_cast<size_t>(t) * sparse_stride(O);
    std::fill(acc, acc + O, T(0));
    const Block r = block_of(I, t, nt);
    for (int i = r.begin; i < r.end; ++i) {
      const T xi = in[i];
      if (xi == T(0)) continue;
      const T* w = wt + static_cast<size_t>(i) * O;
#pragma omp simd
      for (int j = 0; j < O; ++j) acc[j] += xi * w[j];
    }
  }
  for (int j = 0; j < O; ++j) out[j] = b ? b[j] : T(0);
  for (int t = 0; t < nt_used; ++t)
    for (int j = 0; j < O; ++j) out[j] += scratch[static_cast<size_t>(t) * sparse_stride(O) + j];
}

template void linear_forward_sparse_t<float>(float*, const float*, const float*, const float*, int, int, float*);
template void linear_forward_sparse_t<double>(double*, const double*, const double*, const double*, int, int,
                                              double*);
template void linear_forward<float>(float*, const float*, const float*, const float*, const LinearShape&);
template void linear_forward<double>(double*, const double*, const double*, const double*, const LinearShape&);
template void linear_backward<float>(float*, float*, float*, const float*, const float*, const float*,
                                     const LinearShape&);
template void linear_backward<double>(double*, double*, double*, const double*, const double*, const double*,
                                      const LinearShape&);

}  // namespace rcac::nn
