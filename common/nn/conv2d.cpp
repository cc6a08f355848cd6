// conv2d.cpp — Conv2d and ConvTranspose2d kernels. Per-thread partial weight gradients are summed in thread
// order after the parallel region, so results are deterministic for a given thread count.
#include "common/nn/conv2d.h"

#include <algorithm>
#include <cstring>
#include <type_traits>
#include <utility>

#include "common/nn/conv3x3_avx512.h"
#include "common/nn/conv_transpose2d.h"
#include "common/nn/gemm.h"
#include "common/nn/im2col.h"
#include "common/nn/parallel.h"

namespace rcac::nn {

namespace {
enum Slot { kCols = 0, kDw = 1, kDb = 2, kPacked = 3, kPad = 4, kTemp = 5 };

// The AVX-512 direct kernels serve float layers with stride 1 (all but the first conv and the last deconv).
template <class T>
constexpr bool kDirect = std::is_same_v<T, float> && avx512::kAvailable;

// Packs weights once per call into thread 0's kPacked slot (read by every thread afterwards).
// With frozen weights (inference), a layer's packed kernel is packed once and then reused from the cache.
inline float* pack_once(Scratch<float>& ws, int slot_offset, const float* w, int A, int B, bool transpose_flip) {
  const int O = transpose_flip ? B : A, I = transpose_flip ? A : B;
  if (ws.frozen()) {
    if (float* hit = ws.cached(w, transpose_flip)) return hit;
    float* packed = ws.cache(w, transpose_flip, avx512::packed_size(O, I));
    avx512::pack_kernel(packed, w, A, B, transpose_flip);
    return packed;
  }
  float* packed = ws.get(0, kPacked + slot_offset, avx512::packed_size(O, I));
  avx512::pack_kernel(packed, w, A, B, transpose_flip);
  return packed;
}

// Σ of one plane in a fixed order: 16 interleaved partial sums (vectorisable, deterministic), then added up.
template <class T>
inline T plane_sum(const T* g, size_t n) {
  T part[16] = {};
  size_t i = 0;
  for (; i + 16 <= n; i += 16)
#pragma GCC unroll 16
    for (int l = 0; l < 16; ++l) part[l] += g[i + l];
  T acc = 0;
  for (; i < n; ++i) acc += g[i];
  for (int l = 0; l < 16; ++l) acc += part[l];
  return acc;
}

// Thread t's partial dW/db buffers, zeroed (slots kDw/kDb; reduced by reduce_partials).
template <class T>
inline std::pair<T*, T*> zeroed_partials(Scratch<T>& ws, int t, size_t nw, int nb) {
  T* pw = ws.get(t, kDw, nw);
  T* pb = ws.get(t, kDb, nb);
  std::fill(pw, pw + nw, T(0));
  std::fill(pb, pb + nb, T(0));
  return {pw, pb};
}

// The bias gradient of one sample: pb[c] += Σ of plane c of g.
template <class T>
inline void add_plane_sums(T* pb, const T* g, int channels, size_t plane) {
  for (int c = 0; c < channels; ++c) pb[c] += plane_sum(g + c * plane, plane);
}

// Adds every thread's partial dW/db (slots kDw/kDb) into dw/db, thread 0 first.
template <class T>
void reduce_partials(T* dw, T* db, size_t nw, int nb, Scratch<T>& ws, int nt) {
  for (int t = 0; t < nt; ++t) {
    const T* pw = ws.get(t, kDw, nw);
    const T* pb = ws.get(t, kDb, nb);
    for (size_t i = 0; i < nw; ++i) dw[i] += pw[i];
    for (int i = 0; i < nb; ++i) db[i] += pb[i];
  }
}
}  // namespace

template <class T>
void conv2d_forward(T* out, const T* in, const T* w, const T* b, const Conv2dShape& s, Scratch<T>& ws) {
  const int OH = s.out_h(), OW = s.out_w(), K = s.in_c * 9;
  const size_t grid = static_cast<size_t>(OH) * OW, in_sz = static_cast<size_t>(s.in_c) * s.in_h * s.in_w;
  ws.prepare(threads());
  if constexpr (kDirect<T>) {
    if (s.stride == 1) {
      const float* packed = pack_once(ws, 0, w, s.out_c, s.in_c, false);
      const int nt_max = threads();
      if (s.batch < nt_max) {  // e.g. batch-1 inference: the threads share each image by output-channel blocks
        for (int n = 0; n < s.batch; ++n) {
#pragma omp parallel
          {
            const int t = omp_get_thread_num();
            float* temp = ws.get(t, kTemp, avx512::conv_temp_size(s.out_c, s.in_h, s.in_w));  // own lane map
            const Block r = block_of(avx512::out_blocks(s.out_c), t, omp_get_num_threads());
            avx512::conv3x3_valid(out + static_cast<size_t>(n) * s.out_c * grid, in + n * in_sz, packed, b, s.in_c,
                                  s.in_h, s.in_w, s.out_c, temp, r.begin, r.end, s.relu);
          }
        }
        return;
      }
#pragma omp parallel
      {
        const int t = omp_get_thread_num();
        const Block r = block_of(s.batch, t, omp_get_num_threads());
        float* temp = ws.get(t, kTemp, avx512::conv_temp_size(s.out_c, s.in_h, s.in_w));
        for (int n = r.begin; n < r.end; ++n)
          avx512::conv3x3_valid(out + static_cast<size_t>(n) * s.out_c * grid, in + n * in_sz, packed, b, s.in_c,
                                s.in_h, s.in_w, s.out_c, temp, 0, -1, s.relu);
      }
      return;
    }
    if (s.stride == 2) {  // the first encoder layer: through phase planes
      const float* packed = pack_once(ws, 0, w, s.out_c, s.in_c, false);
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
          avx512::conv3x3_s2(out + static_cast<size_t>(n) * s.out_c * grid, phases, packed, b, s.in_c, s.in_h,
                             s.in_w, s.out_c, temp, ob.begin, ob.end, s.relu);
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
  const int nt_max = threads();
  ws.prepare(nt_max);
  int nt_used = 1;
  if constexpr (kDirect<T>) {
    if (s.stride == 1) {
      // dX = valid correlation of zero-padded dY with the transposed, 180°-rotated kernel.
      const float* packed = din ? pack_once(ws, 0, w, s.out_c, s.in_c, true) : nullptr;
#pragma omp parallel
      {
        const int t = omp_get_thread_num(), nt = omp_get_num_threads();
#pragma omp single
        nt_used = nt;
        const Block r = block_of(s.batch, t, nt);
        auto [pw, pb] = zeroed_partials(ws, t, nw, s.out_c);
        float* spread = ws.get(t, kCols, avx512::wgrad_temp_size(s.out_c, OH, OW));
        for (int n = r.begin; n < r.end; ++n) {
          const float* g = dout + static_cast<size_t>(n) * s.out_c * grid;
          avx512::corr3x3_wgrad(pw, g, in + n * in_sz, s.out_c, s.in_c, OH, OW, spread);
          add_plane_sums(pb, g, s.out_c, grid);
          if (din) {
            float* pad = ws.get(t, kPad, static_cast<size_t>(s.out_c) * (OH + 4) * (OW + 4));
            float* temp = ws.get(t, kTemp, avx512::conv_temp_size(s.in_c, OH + 4, OW + 4));
            avx512::pad2(pad, g, s.out_c, OH, OW);
            avx512::conv3x3_valid(din + n * in_sz, pad, packed, nullptr, s.out_c, OH + 4, OW + 4, s.in_c, temp, 0, -1,
                                  false, s.input_relu ? in + n * in_sz : nullptr);
          }
        }
      }
      reduce_partials(dw, db, nw, s.out_c, ws, nt_used);
      return;
    }
    if (s.stride == 2 && !din) {  // the first encoder layer needs only dW: outer products on phase planes
#pragma omp parallel
      {
        const int t = omp_get_thread_num(), nt = omp_get_num_threads();
#pragma omp single
        nt_used = nt;
        const Block r = block_of(s.batch, t, nt);
        auto [pw, pb] = zeroed_partials(ws, t, nw, s.out_c);
        float* phases = ws.get(t, kPad, avx512::phases_size(s.in_c, s.in_h, s.in_w));
        float* scratch = ws.get(t, kCols, avx512::wgrad_temp_size(s.out_c, OH, OW));
        for (int n = r.begin; n < r.end; ++n) {
          const float* g = dout + static_cast<size_t>(n) * s.out_c * grid;
          avx512::to_phases(phases, in + n * in_sz, s.in_c, s.in_h, s.in_w);
          avx512::corr3x3_s2_wgrad(pw, g, phases, s.out_c, s.in_c, s.in_h, s.in_w, scratch);
          add_plane_sums(pb, g, s.out_c, grid);
        }
      }
      reduce_partials(dw, db, nw, s.out_c, ws, nt_used);
      return;
    }
  }
#pragma omp parallel
  {
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
#pragma omp single
    nt_used = nt;
    const Block r = block_of(s.batch, t, nt);
    T* cols = ws.get(t, kCols, K * grid);
    auto [pw, pb] = zeroed_partials(ws, t, nw, s.out_c);
    for (int n = r.begin; n < r.end; ++n) {
      const T* g = dout + static_cast<size_t>(n) * s.out_c * grid;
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
    }
  }
  reduce_partials(dw, db, nw, s.out_c, ws, nt_used);
}

template <class T>
void conv_transpose2d_forward(T* out, const T* in, const T* w, const T* b, const ConvTranspose2dShape& s,
                              Scratch<T>& ws) {
  const int OH = s.out_h(), OW = s.out_w(), K = s.out_c * 9;
  const size_t grid = static_cast<size_t>(s.in_h) * s.in_w, out_plane = static_cast<size_t>(OH) * OW;
  ws.prepare(threads());
  if constexpr (kDirect<T>) {
    if (s.stride == 1 && s.output_padding == 0) {
      // out = valid correlation of the zero-padded input with the transposed, rotated kernel.
      const float* packed = pack_once(ws, 0, w, s.in_c, s.out_c, true);
#pragma omp parallel
      {
        const int t = omp_get_thread_num();
        const Block r = block_of(s.batch, t, omp_get_num_threads());
        float* pad = ws.get(t, kPad, static_cast<size_t>(s.in_c) * (s.in_h + 4) * (s.in_w + 4));
        float* temp = ws.get(t, kTemp, avx512::conv_temp_size(s.out_c, s.in_h + 4, s.in_w + 4));
        for (int n = r.begin; n < r.end; ++n) {
          avx512::pad2(pad, in + n * s.in_c * grid, s.in_c, s.in_h, s.in_w);
          avx512::conv3x3_valid(out + static_cast<size_t>(n) * s.out_c * out_plane, pad, packed, b, s.in_c,
                                s.in_h + 4, s.in_w + 4, s.out_c, temp, 0, -1, s.relu);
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
      gemm(cols, w, in + n * s.in_c * grid, K, static_cast<int>(grid), s.in_c, true, false, false);  // Wᵀ · x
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
  int nt_used = 1;
  if constexpr (kDirect<T>) {
    if (s.stride == 1 && s.output_padding == 0) {
      const float* packed = din ? pack_once(ws, 0, w, s.in_c, s.out_c, false) : nullptr;  // dX = valid corr(dY, w)
#pragma omp parallel
      {
        const int t = omp_get_thread_num(), nt = omp_get_num_threads();
#pragma omp single
        nt_used = nt;
        const Block r = block_of(s.batch, t, nt);
        auto [pw, pb] = zeroed_partials(ws, t, nw, s.out_c);
        float* spread = ws.get(t, kCols, avx512::wgrad_temp_size(s.in_c, s.in_h, s.in_w));
        float* temp = ws.get(t, kTemp, avx512::conv_temp_size(s.in_c, OH, OW));
        for (int n = r.begin; n < r.end; ++n) {
          const float* g = dout + static_cast<size_t>(n) * s.out_c * out_plane;
          const float* x = in + n * s.in_c * grid;
          avx512::corr3x3_wgrad(pw, x, g, s.in_c, s.out_c, s.in_h, s.in_w, spread);  // dW[ci][co][tap]
          if (din)
            avx512::conv3x3_valid(din + n * s.in_c * grid, g, packed, nullptr, s.out_c, OH, OW, s.in_c, temp, 0, -1,
                                  false, s.input_relu ? x : nullptr);
          add_plane_sums(pb, g, s.out_c, out_plane);
        }
      }
      reduce_partials(dw, db, nw, s.out_c, ws, nt_used);
      return;
    }
  }
#pragma omp parallel
  {
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
#pragma omp single
    nt_used = nt;
    const Block r = block_of(s.batch, t, nt);
    T* cols = ws.get(t, kCols, K * grid);
    auto [pw, pb] = zeroed_partials(ws, t, nw, s.out_c);
    for (int n = r.begin; n < r.end; ++n) {
      const T* g = dout + static_cast<size_t>(n) * s.out_c * out_plane;
      const T* x = in + n * s.in_c * grid;
      im2col3x3(cols, g, s.out_c, OH, OW, s.in_h, s.in_w, s.stride);                  // dcols
      gemm(pw, x, cols, s.in_c, K, static_cast<int>(grid), false, true, true);          // dW += x · dcolsᵀ
      if (din) {
        T* di = din + n * s.in_c * grid;
        gemm(di, w, cols, s.in_c, static_cast<int>(grid), K, false, false, false);
        if (s.input_relu)
          for (size_t i = 0; i < s.in_c * grid; ++i) di[i] = x[i] > T(0) ? di[i] : T(0);
      }
      add_plane_sums(pb, g, s.out_c, out_plane);
    }
  }
  reduce_partials(dw, db, nw, s.out_c, ws, nt_used);
}

#define RCAC_CONV_INSTANTIATE(T)                                                                                   \
  template void conv2d_forward<T>(T*, const T*, const T*, const T*, const Conv2dShape&, Scratch<T>&);             \
  template void conv2d_backward<T>(T*, T*, T*, const T*, const T*, const T*, const Conv2dShape&, Scratch<T>&);    \
  template void conv_transpose2d_forward<T>(T*, const T*, const T*, const T*, const ConvTranspose2dShape&,        \
                                            Scratch<T>&);                                                         \
  template void conv_transpose2d_backward<T>(T*, T*, T*, const T*, const T*, const T*,                            \
                                             const ConvTranspose2dShape&, Scratch<T>&);
RCAC_CONV_INSTANTIATE(float)
RCAC_CONV_INSTANTIATE(double)

}  // namespace rcac::nn
