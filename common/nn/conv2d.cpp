// conv2d.cpp — Conv2d forward and backward: AVX-512 kernels for float (stride 1: Winograd or direct; stride 2:
// direct through phase planes), im2col + GEMM otherwise. Per-thread partial weight gradients are summed in thread
// order after the parallel region, so results are deterministic for a given thread count.
#include "common/nn/conv2d.h"

#include <algorithm>
#include <atomic>
#include <cstring>
#include <type_traits>
#include <utility>

#include "common/nn/kernels/conv3x3_avx512.h"
#include "common/nn/kernels/conv_kernels.h"
#include "common/nn/kernels/gemm.h"
#include "common/nn/kernels/im2col.h"
#include "common/nn/parallel.h"

namespace rcac::nn {

using namespace conv_detail;

namespace {
std::atomic<int> g_kernel{static_cast<int>(Conv3x3Kernel::kWinograd)};
}  // namespace
void set_conv3x3_kernel(Conv3x3Kernel k) { g_kernel.store(static_cast<int>(k), std::memory_order_relaxed); }
Conv3x3Kernel conv3x3_kernel() { return static_cast<Conv3x3Kernel>(g_kernel.load(std::memory_order_relaxed)); }
const char* conv3x3_kernel_name(Conv3x3Kernel k) {
  return k == Conv3x3Kernel::kWinograd ? "winograd" : k == Conv3x3Kernel::kDirect ? "direct" : "gemm";
}


template <class T>
void conv2d_forward(T* out, const T* in, const T* w, const T* b, const Conv2dShape& s, Scratch<T>& ws) {
  const int OH = s.out_h(), OW = s.out_w(), K = s.in_c * 9;
  const size_t grid = static_cast<size_t>(OH) * OW, in_sz = static_cast<size_t>(s.in_c) * s.in_h * s.in_w;
  ws.prepare(threads());
  if constexpr (std::is_same_v<T, float>) if (direct_kernels<T>()) {
    if (s.stride == 1) {
      const int nt_max = threads();
      const Stride1Pass pass = stride1_pass(ws, w, s.out_c, s.in_c, false, s.bf16);
      if (s.batch < nt_max) {  // e.g. batch-1 inference: the threads share each image
        for (int n = 0; n < s.batch; ++n) {
#pragma omp parallel
          pass.valid_shared(out + static_cast<size_t>(n) * s.out_c * grid, in + n * in_sz, b, s.in_c, s.in_h, s.in_w,
                            s.out_c, ws, omp_get_thread_num(), omp_get_num_threads(), s.relu);
        }
        return;
      }
#pragma omp parallel
      {
        const int t = omp_get_thread_num();
        const Block r = block_of(s.batch, t, omp_get_num_threads());
        for (int n = r.begin; n < r.end; ++n)
          pass.valid(out + static_cast<size_t>(n) * s.out_c * grid, in + n * in_sz, b, s.in_c, s.in_h, s.in_w,
                     s.out_c, ws, t, 0, -1, s.relu);
      }
      return;
    }
    if (s.stride == 2) {  // the first encoder layer: through phase planes
      const float* packed =
          pack_once(ws, 0, w, s.out_c, s.in_c, false, s.bf16 ? Packing::kBf16 : Packing::kDirect);
      const bool share = s.batch < threads();  // small batches: threads split output channels instead
#pragma omp parallel
      {
        const int t = omp_get_thread_num(), nt = omp_get_num_threads();
        const Block r = share ? Block{0, s.batch} : block_of(s.batch, t, nt);
        const Block ob = share ? block_of(avx512::out_blocks(s.out_c), t, nt) : Block{0, -1};
        float* phases = ws.get(t, kPad, avx512::phases_size(s.in_c, s.in_h, s.in_w));
        float* temp = ws.get(t, kTemp, avx512::conv_s2_temp_size(s.out_c, s.in_h, s.in_w));
        for (int n = r.begin; n < r.end; ++n) {
          avx512::to_phases(phases, in + n * in_sz, s.in_c, s.in_h, s.in_w);
          float* o = out + static_cast<size_t>(n) * s.out_c * grid;
          if (s.bf16) {
            float* work = ws.get(t, kPairs, bf16::s2_work_size(s.in_c, s.in_h, s.in_w, s.out_c));
            bf16::s2(o, phases, packed, b, s.in_c, s.in_h, s.in_w, s.out_c, work, ob.begin, ob.end, s.relu);
          } else {
            avx512::conv3x3_s2(o, phases, packed, b, s.in_c, s.in_h, s.in_w, s.out_c, temp, ob.begin, ob.end,
                               s.relu);
          }
        }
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
      im2col3x3(cols, in + n * in_sz, s.in_c, s.in_h, s.in_w, OH, OW, s.stride);
      T* o = out + static_cast<size_t>(n) * s.out_c * grid;
      gemm(o, w, cols, s.out_c, static_cast<int>(grid), K, false, false, false);
      for (int c = 0; c < s.out_c; ++c) {
        T* oc = o + c * grid;
        const T bc = b[c];
        for (size_t i = 0; i < grid; ++i) oc[i] += bc;
        if (s.relu)
          for (size_t i = 0; i < grid; ++i) oc[i] = oc[i] > T(0) ? oc[i] : T(0);
      }
    }
  }
}

template <class T>
void conv2d_backward(T* din, T* dw, T* db, const T* dout, const T* in, const T* w, const Conv2dShape& s,
                     Scratch<T>& ws) {
  const int OH = s.out_h(), OW = s.out_w(), K = s.in_c * 9;
  const size_t grid = static_cast<size_t>(OH) * OW, in_sz = static_cast<size_t>(s.in_c) * s.in_h * s.in_w;
  const size_t nw = static_cast<size_t>(s.out_c) * K;
  ws.prepare(threads());
  if constexpr (std::is_same_v<T, float>) if (direct_kernels<T>()) {
    if (s.stride == 1) {
      // dX = valid correlation of zero-padded dY with the transposed, 180°-rotated kernel.
      const Stride1Pass pass = din ? stride1_pass(ws, w, s.out_c, s.in_c, true, s.bf16) : Stride1Pass{};
      backward_over_samples(dw, db, nw, s.out_c, s.batch, ws, [&](int t, int n, float* pw, float* pb) {
        const float* g = dout + static_cast<size_t>(n) * s.out_c * grid;
        wgrad_pass(pw, g, in + n * in_sz, s.out_c, s.in_c, OH, OW, ws, t, s.bf16);
        add_plane_sums(pb, g, s.out_c, grid);
        if (din)
          pass.full(din + n * in_sz, g, nullptr, s.out_c, OH, OW, s.in_c, ws, t, false,
                    s.input_relu ? in + n * in_sz : nullptr);
      });
      return;
    }
    if (s.stride == 2 && !din) {  // the first encoder layer needs only dW: outer products on phase planes
      backward_over_samples(dw, db, nw, s.out_c, s.batch, ws, [&](int t, int n, float* pw, float* pb) {
        const float* g = dout + static_cast<size_t>(n) * s.out_c * grid;
        float* phases = ws.get(t, kPad, avx512::phases_size(s.in_c, s.in_h, s.in_w));
        avx512::to_phases(phases, in + n * in_sz, s.in_c, s.in_h, s.in_w);
        if (s.bf16) {
          float* work = ws.get(t, kB16, bf16::s2_wgrad_work_size(s.out_c, s.in_c, s.in_h, s.in_w));
          bf16::s2_wgrad(pw, g, phases, s.out_c, s.in_c, s.in_h, s.in_w, work);
        } else {
          avx512::corr3x3_s2_wgrad(pw, g, phases, s.out_c, s.in_c, s.in_h, s.in_w,
                                   ws.get(t, kCols, avx512::wgrad_temp_size(s.out_c, OH, OW)));
        }
        add_plane_sums(pb, g, s.out_c, grid);
      });
      return;
    }
  }
  backward_over_samples(dw, db, nw, s.out_c, s.batch, ws, [&](int t, int n, T* pw, T* pb) {
    const T* g = dout + static_cast<size_t>(n) * s.out_c * grid;
    T* cols = ws.get(t, kCols, K * grid);
    im2col3x3(cols, in + n * in_sz, s.in_c, s.in_h, s.in_w, OH, OW, s.stride);
    gemm(pw, g, cols, s.out_c, K, static_cast<int>(grid), false, true, true);  // dW += dout · colsᵀ
    add_plane_sums(pb, g, s.out_c, grid);
    if (din) {
      gemm(cols, w, g, K, static_cast<int>(grid), s.out_c, true, false, false);  // dcols = Wᵀ · dout
      T* di = din + n * in_sz;
      std::fill(di, di + in_sz, T(0));
      col2im3x3_add(di, cols, s.in_c, s.in_h, s.in_w, OH, OW, s.stride);
      if (s.input_relu) {
        const T* x = in + n * in_sz;
        for (size_t i = 0; i < in_sz; ++i) di[i] = x[i] > T(0) ? di[i] : T(0);
      }
    }
  });
}

template void conv2d_forward<float>(float*, const float*, const float*, const float*, const Conv2dShape&,
                                    Scratch<float>&);
template void conv2d_forward<double>(double*, const double*, const double*, const double*, const Conv2dShape&,
                                     Scratch<double>&);
template void conv2d_backward<float>(float*, float*, float*, const float*, const float*, const float*,
                                     const Conv2dShape&, Scratch<float>&);
template void conv2d_backward<double>(double*, double*, double*, const double*, const double*, const double*,
                                      const Conv2dShape&, Scratch<double>&);

}  // namespace rcac::nn
