// conv_kernels.h — how the conv layers (conv2d.cpp, conv_transpose2d.cpp) reach the hand-written kernels of this
// folder: the scratch slots, when the AVX-512 kernels apply, weight packing (cached when frozen), the stride-1 pass
// in fp32 (Winograd or direct) or bf16 (Stride1Pass), the weight-gradient pass, deterministic plane sums and the
// thread-order reduction of per-thread partial gradients. The stride-2 first conv calls its phase-plane kernels
// (conv3x3_avx512.h, conv3x3_bf16.h) directly, and every layer's matrix products go through gemm.h (im2col.h on the
// portable path). Never included outside those two layers.
#pragma once

#include <algorithm>
#include <cstddef>
#include <type_traits>
#include <utility>

#include "common/nn/bf16.h"
#include "common/nn/conv2d.h"
#include "common/nn/kernels/conv3x3_avx512.h"
#include "common/nn/kernels/conv3x3_bf16.h"
#include "common/nn/parallel.h"
#include "common/nn/scratch.h"
#include "common/nn/kernels/winograd_avx512.h"
#include "common/nn/kernels/winograd_bf16.h"

namespace rcac::nn::conv_detail {

enum Slot { kCols = 0, kDw = 1, kDb = 2, kPacked = 3, kPad = 4, kTemp = 5, kPairs = 6, kB16 = 7 };

// The AVX-512 kernels serve float layers with stride 1 (all but the first conv and the last deconv; Winograd or
// direct, see conv3x3_kernel()) and the stride-2 first conv (direct, on phase planes).
// Where the CPU has no AVX-512 (avx512::available()) or the run names conv_kernel gemm, every layer takes the
// im2col + GEMM path.
template <class T>
inline bool direct_kernels() {
  if constexpr (std::is_same_v<T, float>)
    return avx512::available() && conv3x3_kernel() != Conv3x3Kernel::kGemm;
  else
    return false;
}

// Packs weights once per call into thread 0's kPacked slot (read by every thread afterwards), for the direct
// kernels or (wino) the Winograd one. With frozen weights (inference), a layer's packed kernel is packed once and
// then reused from the cache.
// kBf16: the bf16 kernels' packing (bf16::pack_valid: AMX tiles or channel pairs, as bf16::impl() says).
// kBf16Winograd: the bf16 Winograd kernel's (bf16::pack_winograd).
enum class Packing { kDirect, kWinograd, kBf16, kBf16Winograd, kCount };
inline float* pack_once(Scratch<float>& ws, int slot_offset, const float* w, int A, int B, bool transpose_flip,
                        Packing how = Packing::kDirect) {
  const int O = transpose_flip ? B : A, I = transpose_flip ? A : B;
  const size_t n = how == Packing::kWinograd       ? avx512::winograd_packed_size(O, I)
                   : how == Packing::kBf16         ? bf16::valid_packed_size(O, I)
                   : how == Packing::kBf16Winograd ? bf16::winograd_packed_size(O, I)
                                                   : avx512::packed_size(O, I);
  auto pack = [&](float* packed) {
    if (how == Packing::kWinograd)
      avx512::pack_winograd(packed, w, A, B, transpose_flip);
    else if (how == Packing::kBf16)
      bf16::pack_valid(packed, w, A, B, transpose_flip);
    else if (how == Packing::kBf16Winograd)
      bf16::pack_winograd(packed, w, A, B, transpose_flip);
    else
      avx512::pack_kernel(packed, w, A, B, transpose_flip);
    return packed;
  };
  // One cache key per layout: the bf16 direct packing differs by implementation (AMX tiles or channel pairs), so
  // its keys follow every Packing value's.
  const int kind =
      how == Packing::kBf16 ? static_cast<int>(Packing::kCount) + static_cast<int>(bf16::impl()) : static_cast<int>(how);
  const int layout = kind * 2 + (transpose_flip ? 1 : 0);
  if (ws.frozen()) {
    if (float* hit = ws.cached(w, layout)) return hit;
    return pack(ws.cache(w, layout, n));
  }
  return pack(ws.get(0, kPacked + slot_offset, n));
}

// One layer call's stride-1 3×3 pass, with the kernel conv3x3_kernel() chose when it was packed — or, for a
// bf16 layer, the bf16 kernel bf16::variant() chose (direct or Winograd): valid() on the input as it is, full() on the input zero-padded by 2
// (transposed-conv forward, conv input gradient). Thread t's temporaries come from ws.
struct Stride1Pass {
  bool wino = false;
  bool bf16 = false;
  const float* packed = nullptr;
  void valid(float* out, const float* in, const float* bias, int I, int H, int W, int O, Scratch<float>& ws, int t,
             int block_begin = 0, int block_end = -1, bool relu = false, const float* gate = nullptr) const {
    if (bf16 && wino) {
      float* temp = ws.get(t, kTemp, bf16::winograd_temp_size(I, H, W, O));
      bf16::conv3x3_winograd(out, in, packed, bias, I, H, W, O, temp, block_begin, block_end, relu, gate);
    } else if (bf16) {
      float* work = ws.get(t, kPairs, bf16::valid_work_size(I, H, W, 0, O));
      bf16::valid(out, in, packed, bias, I, H, W, 0, O, work, block_begin, block_end, relu, gate);
    } else if (wino) {
      float* temp = ws.get(t, kTemp, avx512::winograd_temp_size(I, H, W, O));
      avx512::conv3x3_winograd(out, in, packed, bias, I, H, W, O, temp, block_begin, block_end, relu, gate);
    } else {
      float* temp = ws.get(t, kTemp, avx512::conv_temp_size(O, H, W));
      avx512::conv3x3_valid(out, in, packed, bias, I, H, W, O, temp, block_begin, block_end, relu, gate);
    }
  }
  // Thread t of nt computes its share of one image: a band of tiles (Winograd) or of output channels (direct).
  void valid_shared(float* out, const float* in, const float* bias, int I, int H, int W, int O, Scratch<float>& ws,
                    int t, int nt, bool relu) const {
    if (wino) {
      float* temp = ws.get(t, kTemp, avx512::winograd_temp_size(I, H, W, O));
      if (bf16)
        bf16::conv3x3_winograd(out, in, packed, bias, I, H, W, O, temp, 0, -1, relu, nullptr, 0, t, nt);
      else
        avx512::conv3x3_winograd(out, in, packed, bias, I, H, W, O, temp, 0, -1, relu, nullptr, 0, t, nt);
      return;
    }
    const Block r = block_of(avx512::out_blocks(O), t, nt);
    valid(out, in, bias, I, H, W, O, ws, t, r.begin, r.end, relu);
  }
  void full(float* out, const float* in, const float* bias, int I, int H, int W, int O, Scratch<float>& ws, int t,
            bool relu = false, const float* gate = nullptr) const {
    if (bf16 && wino) {  // the zero border is implicit
      float* temp = ws.get(t, kTemp, bf16::winograd_temp_size(I, H, W, O, 2));
      bf16::conv3x3_winograd(out, in, packed, bias, I, H, W, O, temp, 0, -1, relu, gate, 2);
      return;
    }
    if (bf16) {
      float* work = ws.get(t, kPairs, bf16::valid_work_size(I, H, W, 2, O));
      bf16::valid(out, in, packed, bias, I, H, W, 2, O, work, 0, -1, relu, gate);
      return;
    }
    if (wino) {  // the zero border is implicit
      float* temp = ws.get(t, kTemp, avx512::winograd_temp_size(I, H, W, O, 2));
      avx512::conv3x3_winograd(out, in, packed, bias, I, H, W, O, temp, 0, -1, relu, gate, 2);
      return;
    }
    float* padded = ws.get(t, kPad, static_cast<size_t>(I) * (H + 4) * (W + 4));
    avx512::pad2(padded, in, I, H, W);
    valid(out, padded, bias, I, H + 4, W + 4, O, ws, t, 0, -1, relu, gate);
  }
};
inline Stride1Pass stride1_pass(Scratch<float>& ws, const float* w, int A, int B, bool transpose_flip,
                                bool use_bf16 = false) {
  if (use_bf16) {
    const bool wino = bf16::variant() == bf16::Variant::kWinograd;
    return {wino, true, pack_once(ws, 0, w, A, B, transpose_flip, wino ? Packing::kBf16Winograd : Packing::kBf16)};
  }
  const bool wino = conv3x3_kernel() == Conv3x3Kernel::kWinograd;
  return {wino, false, pack_once(ws, 0, w, A, B, transpose_flip, wino ? Packing::kWinograd : Packing::kDirect)};
}

// dK += the weight gradient of one sample's stride-1 pass (as avx512::corr3x3_wgrad), in bf16 where asked.
inline void wgrad_pass(float* dK, const float* A, const float* B, int na, int nb, int OH, int OW, Scratch<float>& ws,
                       int t, bool use_bf16) {
  if (use_bf16) {
    bf16::wgrad(dK, A, B, na, nb, OH, OW, ws.get(t, kB16, bf16::wgrad_work_size(na, nb, OH, OW)));
  } else {
    avx512::corr3x3_wgrad(dK, A, B, na, nb, OH, OW, ws.get(t, kCols, avx512::wgrad_temp_size(na, OH, OW)));
  }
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

// The shape of every backward pass here: each thread takes a static block of samples, accumulates dW/db into its
// own zeroed partials through body(thread, sample, pw, pb), and the partials are added in thread order.
template <class T, class Body>
void backward_over_samples(T* dw, T* db, size_t nw, int nb, int batch, Scratch<T>& ws, Body&& body) {
  ws.prepare(threads());
  int nt_used = 1;
#pragma omp parallel
  {
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
#pragma omp single
    nt_used = nt;
    const Block r = block_of(batch, t, nt);
    auto [pw, pb] = zeroed_partials(ws, t, nw, nb);
    for (int n = r.begin; n < r.end; ++n) body(t, n, pw, pb);
  }
  reduce_partials(dw, db, nw, nb, ws, nt_used);
}

}  // namespace rcac::nn::conv_detail
