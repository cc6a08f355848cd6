// winograd_bf16.cpp — the bf16 Winograd kernel of winograd_bf16.h: packing of U as bf16 pairs, the transformed
// input paired in place, the emulated products (winograd_bf16_kernels.h) and the choice between them and the native
// ones (winograd_bf16_native.cpp); the transforms are avx512::winograd's. Never calls the native products unless the
// CPU said it has AVX512-BF16.
#include "common/nn/kernels/winograd_bf16.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "common/nn/bf16.h"
#include "common/nn/kernels/winograd_avx512.h"
#include "common/nn/kernels/winograd_bf16_kernels.h"

namespace rcac::nn::bf16 {

#if defined(RCAC_KERNELS_AVX512) && defined(RCAC_BF16_NATIVE_TU)
namespace native {
void winograd_products(float* M, const uint32_t* V2, size_t v2plane, const uint32_t* U2, int I2, int OB, int ob0,
                       int ob1, int tpad, int t0);
}  // namespace native
#endif

namespace {
inline int up_to(int n, int m) { return (n + m - 1) / m * m; }
inline int pairs_of(int c) { return (c + 1) / 2; }
constexpr int kOB = 8;  // avx512::kOutBlock
}  // namespace

size_t winograd_packed_size(int O, int I) { return static_cast<size_t>(16) * up_to(O, kOB) * pairs_of(I); }

void pack_winograd(float* packed, const float* w, int A, int B, bool transpose_flip) {
  const int O = transpose_flip ? B : A, I = transpose_flip ? A : B, I2 = pairs_of(I), OB = up_to(O, kOB) / kOB;
  thread_local std::vector<float> u;  // U in fp32: [16][OB][I][8]
  u.resize(avx512::winograd_packed_size(O, I));
  avx512::pack_winograd(u.data(), w, A, B, transpose_flip);
  for (int xn = 0; xn < 16; ++xn)
    for (int ob = 0; ob < OB; ++ob)
      for (int i2 = 0; i2 < I2; ++i2)
        for (int j = 0; j < kOB; ++j) {
          const float* src = u.data() + (static_cast<size_t>(xn) * OB + ob) * I * kOB;
          const uint32_t lo = round_bits(src[static_cast<size_t>(2 * i2) * kOB + j]);
          const uint32_t hi = 2 * i2 + 1 < I ? round_bits(src[static_cast<size_t>(2 * i2 + 1) * kOB + j]) : 0u;
          const uint32_t word = lo | (hi << 16);
          std::memcpy(packed + ((static_cast<size_t>(xn) * OB + ob) * I2 + i2) * kOB + j, &word, sizeof word);
        }
}

size_t winograd_temp_size(int I, int H, int W, int O, int pad) { return avx512::winograd_temp_size(I, H, W, O, pad); }

#if defined(RCAC_KERNELS_AVX512)
RCAC_AVX512_BEGIN

namespace {
// V ([16][I][tpad] floats, planes v_plane(I, tpad) apart) → V2 ([16][ceil(I/2)][tpad] bf16 pairs, planes
// v_plane(I2, tpad) apart) over lanes [tb, te), in place: every word is written at or before the place its own
// floats were read from, and every float still to be read lies after it.
void pair_in_place(float* V, int I, int tpad, int tb, int te) {
  const int I2 = pairs_of(I);
  const size_t vp = avx512::winograd::v_plane(I, tpad), v2p = avx512::winograd::v_plane(I2, tpad);
  auto* V2 = reinterpret_cast<uint32_t*>(V);
  for (int xn = 0; xn < 16; ++xn)
    for (int i2 = 0; i2 < I2; ++i2) {
      const float* lo = V + xn * vp + static_cast<size_t>(2 * i2) * tpad;
      const float* hi = 2 * i2 + 1 < I ? lo + tpad : nullptr;
      uint32_t* dst = V2 + xn * v2p + static_cast<size_t>(i2) * tpad;
      for (int t = tb; t < te; t += 16) {
        const __m512i a = _mm512_srli_epi32(round_hi(_mm512_loadu_ps(lo + t)), 16);
        const __m512i b = hi ? round_hi(_mm512_loadu_ps(hi + t)) : _mm512_setzero_si512();
        _mm512_storeu_si512(dst + t, _mm512_or_si512(a, b));
      }
    }
}

void products_any(float* M, const uint32_t* V2, size_t v2plane, const uint32_t* U2, int I2, int OB, int ob0, int ob1,
                  int tpad, int t0, bool native) {
#if defined(RCAC_BF16_NATIVE_TU)
  if (native) return native::winograd_products(M, V2, v2plane, U2, I2, OB, ob0, ob1, tpad, t0);
#endif
  (void)native;
  winograd_products<EmulatedDot>(M, V2, v2plane, U2, I2, OB, ob0, ob1, tpad, t0);
}
}  // namespace

void conv3x3_winograd(float* out, const float* in, const float* packed, const float* bias, int I, int H, int W, int O,
                      float* temp, int block_begin, int block_end, bool relu, const float* gate, int pad, int part,
                      int parts) {
  namespace wg = avx512::winograd;
  const int OH = H + 2 * pad - 2, OW = W + 2 * pad - 2, TH = (OH + 1) / 2, TW = (OW + 1) / 2, T = TH * TW;
  const int tpad = wg::tiles_pad(T), I2 = pairs_of(I);
  const int OB = up_to(O, kOB) / kOB;
  if (block_end < 0 || block_end > OB) block_end = OB;
  const int ty0 = part * (TH / parts) + std::min(part, TH % parts);  // as avx512::conv3x3_winograd's parts
  const int ty1 = ty0 + TH / parts + (part < TH % parts ? 1 : 0);
  const int t_begin = ty0 * TW, t_end = ty1 * TW;
  const Impl which = impl() == Impl::kEmulated ? Impl::kEmulated : Impl::kNative;
  count_kernel_call(which);
  float* V = temp;
  float* M = temp + 16 * wg::v_plane(I, tpad);
  wg::input_transform(V, in, I, H, W, pad, ty0, ty1, TW, tpad);
  // The products read whole blocks of 48 tiles: pair every lane they read. Lanes past t_end hold whatever the
  // scratch held (not always finite numbers once reinterpreted); lanes are independent tiles, and the output
  // transform never loads theirs.
  pair_in_place(V, I, tpad, t_begin, t_begin + up_to(t_end - t_begin, wg::kTileBlock));
  const auto* V2 = reinterpret_cast<const uint32_t*>(V);
  const auto* U2 = reinterpret_cast<const uint32_t*>(packed);
  for (int t0 = t_begin; t0 < t_end; t0 += wg::kTileBlock) {
    products_any(M, V2, wg::v_plane(I2, tpad), U2, I2, OB, block_begin, block_end, tpad, t0, which == Impl::kNative);
    for (int ob = block_begin; ob < block_end; ++ob)
      wg::output_transform(out, M + static_cast<size_t>(ob - block_begin) * 16 * kOB * wg::kTileBlock, t0,
                           std::min(t0 + wg::kTileBlock, t_end), ob, O, OH, OW, TW, bias, relu, gate);
  }
}

RCAC_REGION_END
#else

void conv3x3_winograd(float*, const float*, const float*, const float*, int, int, int, int, float*, int, int, bool,
                      const float*, int, int, int) {
  throw std::logic_error("bf16::conv3x3_winograd: built without AVX-512");
}

#endif

}  // namespace rcac::nn::bf16
