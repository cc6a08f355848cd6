// winograd_bf16_kernels.h — the products of the bf16 Winograd kernel (winograd_bf16.h), written once over the dot
// product `Dot` (bf16_dot.h) and instantiated native (winograd_bf16_native.cpp) and emulated (winograd_bf16.cpp).
// Internal linkage only (see bf16_dot.h).
#pragma once

#include "common/nn/kernels/avx512_target.h"

#if defined(RCAC_KERNELS_AVX512)
#include <immintrin.h>

#include <cstddef>
#include <cstdint>

#include "common/nn/kernels/bf16_dot.h"
#include "common/nn/kernels/conv3x3_avx512.h"
#include "common/nn/kernels/winograd_avx512.h"

RCAC_AVX512_BEGIN

namespace rcac::nn::bf16 {
namespace {

// M[ob − ob0][xn][j][k] = Σ_i2 U2[xn][ob][i2][j] · V2[xn][i2][t0 + k] (each a pair of input channels) for the 8
// channels of each block ob in [ob0, ob1) and 48 tiles from t0: 8 × 48 in 24 accumulators, as the fp32 products.
// V2's planes are v2plane words apart, its channel pairs tpad words apart.
template <class Dot>
void winograd_products(float* M, const uint32_t* V2, size_t v2plane, const uint32_t* U2, int I2, int OB, int ob0,
                       int ob1, int tpad, int t0) {
  constexpr int kOB = avx512::kOutBlock, kTB = avx512::winograd::kTileBlock;
  for (int xn = 0; xn < 16; ++xn)
    for (int ob = ob0; ob < ob1; ++ob) {
      const uint32_t* vb = V2 + xn * v2plane + t0;
      const uint32_t* ub = U2 + (static_cast<size_t>(xn) * OB + ob) * I2 * kOB;
      __m512 acc[kOB][3];
#pragma GCC unroll 8
      for (int j = 0; j < kOB; ++j)
#pragma GCC unroll 3
        for (int k = 0; k < 3; ++k) acc[j][k] = _mm512_setzero_ps();
      for (int i = 0; i < I2; ++i) {
        const uint32_t* vi = vb + static_cast<size_t>(i) * tpad;
        const __m512i x0 = _mm512_loadu_si512(vi), x1 = _mm512_loadu_si512(vi + 16), x2 = _mm512_loadu_si512(vi + 32);
        const uint32_t* ui = ub + static_cast<size_t>(i) * kOB;
#pragma GCC unroll 8
        for (int j = 0; j < kOB; ++j) {
          const __m512i wv = _mm512_set1_epi32(static_cast<int>(ui[j]));
          acc[j][0] = Dot::dp(acc[j][0], x0, wv);
          acc[j][1] = Dot::dp(acc[j][1], x1, wv);
          acc[j][2] = Dot::dp(acc[j][2], x2, wv);
        }
      }
      float* mb = M + (static_cast<size_t>(ob - ob0) * 16 + xn) * kOB * kTB;
#pragma GCC unroll 8
      for (int j = 0; j < kOB; ++j)
#pragma GCC unroll 3
        for (int k = 0; k < 3; ++k) _mm512_storeu_ps(mb + j * kTB + 16 * k, acc[j][k]);
    }
}

}  // namespace
}  // namespace rcac::nn::bf16

RCAC_REGION_END
#endif
