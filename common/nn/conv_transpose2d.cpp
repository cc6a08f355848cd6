// conv_transpose2d.cpp — ConvTranspose2d forward and backward: for float with stride 1, the AVX-512 valid
// correlation (Winograd or direct, conv3x3_kernel()) on the zero-padded input (forward) and on dY (input
// gradient) plus the outer-product weight gradient; col2im + GEMM otherwise (gemm_bf16.h's for a bf16 layer).
// Deterministic for a given thread count, like conv2d.cpp.
#include "common/nn/conv_transpose2d.h"

#include "common/nn/conv2d.h"

#include <algorithm>
#include <cstring>
#include <type_traits>
#include <utility>

#include "common/nn/kernels/conv_kernels.h"
#include "common/nn/kernels/gemm.h"
#include "common/nn/kernels/gemm_bf16.h"
#include "common/nn/kernels/im2col.h"
#include "common/nn/parallel.h"

namespace rcac::nn {

using namespace conv_detail;

template <class T>
void conv_transpose2d_forward(T* out, const T* in, const T* w, const T* b, const ConvTranspose2dShape& s,
                              Scratch<T>& ws) {
  const int OH = s.out_h(), OW = s.out_w(), K = s.out_c * 9;
  const size_t grid = static_cast<size_t>(s.in_h) * s.in_w, out_plane = static_cast<size_t>(OH) * OW;
  ws.prepare(threads());
  if constexpr (std::is_same_v<T, float>) if (direct_kernels<T>()) {
    if (s.stride == 1 && s.output_padding == 0) {
      // out = valid correlation of the zero-padded input with the transposed, rotated kernel.
      const Stride1Pass pass = stride1_pass(ws, w, s.in_c, s.out_c, true, s.bf16);
#pragma omp parallel
      {
        const int t = omp_get_thread_num();
        const Block r = block_of(s.batch, t, omp_get_num_threads());
        for (int n = r.begin; n < r.end; ++n)
          pass.full(out + static_cast<size_t>(n) * s.out_c * out_plane, in + n * s.in_c * grid, b, s.in_c, s.in_h,
                    s.in_w, s.out_c, ws, t, s.relu);
      }
      return;
    }
  }
#pragma omp parallel
  {
    const int t = omp_get_thread_num();
    const Block r = block_of(s.batch, t, omp_get_num_threads());
    T* cols = ws.get(t, kCols, K * grid);
    for (int n = r.begin; n < r.end; ++n) {
      gemm_as(s.bf16, cols, w, in + n * s.in_c * grid, K, static_cast<int>(grid), s.in_c, true, false, false);  // Wᵀ·x
      T* o = out + static_cast<size_t>(n) * s.out_c * out_plane;
      for (int c = 0; c < s.out_c; ++c) std::fill(o + c * out_plane, o + (c + 1) * out_plane, b[c]);
      col2im3x3_add(o, cols, s.out_c, OH, OW, s.in_h, s.in_w, s.stride);
      if (s.relu)
        for (size_t i = 0; i < s.out_c * out_plane; ++i) o[i] = o[i] > T(0) ? o[i] : T(0);
    }
  }
}

template <class T>
void conv_transpose2d_backward(T* din, T* dw, T* db, const T* dout, const T* in, const T* w,
                               const ConvTranspose2dShape& s, Scratch<T>& ws) {
  const int OH = s.out_h(), OW = s.out_w(), K = s.out_c * 9;
  const size_t grid = static_cast<size_t>(s.in_h) * s.in_w, out_plane = static_cast<size_t>(OH) * OW;
  const size_t nw = static_cast<size_t>(s.in_c) * K;
  ws.prepare(threads());
  if constexpr (std::is_same_v<T, float>) if (direct_kernels<T>()) {
    if (s.stride == 1 && s.output_padding == 0) {
      const Stride1Pass pass =
          din ? stride1_pass(ws, w, s.in_c, s.out_c, false, s.bf16) : Stride1Pass{};  // dX = corr(dY, w)
      backward_over_samples(dw, db, nw, s.out_c, s.batch, ws, [&](int t, int n, float* pw, float* pb) {
        const float* g = dout + static_cast<size_t>(n) * s.out_c * out_plane;
        const float* x = in + n * s.in_c * grid;
        wgrad_pass(pw, x, g, s.in_c, s.out_c, s.in_h, s.in_w, ws, t, s.bf16);  // dW[ci][co][tap]
        if (din) {
          pass.valid(din + n * s.in_c * grid, g, nullptr, s.out_c, OH, OW, s.in_c, ws, t, 0, -1, false,
                     s.input_relu ? x : nullptr);
        }
        add_plane_sums(pb, g, s.out_c, out_plane);
      });
      return;
    }
  }
  backward_over_samples(dw, db, nw, s.out_c, s.batch, ws, [&](int t, int n, T* pw, T* pb) {
    const T* g = dout + static_cast<size_t>(n) * s.out_c * out_plane;
    const T* x = in + n * s.in_c * grid;
    T* cols = ws.get(t, kCols, K * grid);
    im2col3x3(cols, g, s.out_c, OH, OW, s.in_h, s.in_w, s.stride);                  // dcols
    gemm_as(s.bf16, pw, x, cols, s.in_c, K, static_cast<int>(grid), false, true, true);  // dW += x · dcolsᵀ
    if (din) {
      T* di = din + n * s.in_c * grid;
      gemm_as(s.bf16, di, w, cols, s.in_c, static_cast<int>(grid), K, false, false, false);
      if (s.input_relu)
        for (size_t i = 0; i < s.in_c * grid; ++i) di[i] = x[i] > T(0) ? di[i] : T(0);
    }
    add_plane_sums(pb, g, s.out_c, out_plane);
  });
}

template void conv_transpose2d_forward<float>(float*, const float*, const float*, const float*,
                                              const ConvTranspose2dShape&, Scratch<float>&);
template void conv_transpose2d_forward<double>(double*, const double*, const double*, const double*,
                                               const ConvTranspose2dShape&, Scratch<double>&);
template void conv_transpose2d_backward<float>(float*, float*, float*, const float*, const float*, const float*,
                                               const ConvTranspose2dShape&, Scratch<float>&);
template void conv_transpose2d_backward<double>(double*, double*, double*, const double*, const double*,
                                                const double*, const ConvTranspose2dShape&, Scratch<double>&);

}  // namespace rcac::nn
