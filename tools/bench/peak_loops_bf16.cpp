// peak_loops_bf16.cpp — the bf16 loops of peak_loops.h, on vdpbf16ps: AVX-512 + AVX512-BF16 code inside a region
// (common/nn/kernels/avx512_target.h) whatever the build's -march; called only where the CPU has AVX512-BF16
// (bench_peak.cpp asks bf16::missing_isa()). Nothing else may be compiled into this file.
#include <immintrin.h>

#include <cstdint>

#include "common/nn/kernels/avx512_target.h"

#if !defined(RCAC_KERNELS_AVX512)
#error "peak_loops_bf16.cpp needs GCC's target regions (common/nn/kernels/avx512_target.h)"
#endif

RCAC_AVX512_BEGIN
RCAC_BF16_BEGIN
#include "tools/bench/accumulator_sum.h"

namespace rcac::bench {

namespace {
inline __m512 dp(__m512 acc, __m512i a, __m512i b) {
  return _mm512_dpbf16_ps(acc, reinterpret_cast<__m512bh&>(a), reinterpret_cast<__m512bh&>(b));
}
// An L1-resident block of bf16 pairs (small values: the sums stay finite).
struct L1Block {
  alignas(64) uint32_t w[1024 + 16];
  L1Block() {
    for (auto& x : w) x = 0x3c003c00u;  // (2⁻⁷, 2⁻⁷)
  }
};

// 8 output channels × 3 vectors of positions, one input pair and tap per step: the direct kernel's inner loop.
template <int kShift>
double direct_mix(long steps) {
  static L1Block block;
  __m512 acc[24];
  for (auto& a : acc) a = _mm512_setzero_ps();
  const uint32_t* x = block.w + kShift;  // kShift words: every vector load crosses a cache line
  const uint32_t* k = block.w + 512;
  for (long n = 0; n < steps; ++n) {
    const int o = static_cast<int>((n & 7) * 48);
    const __m512i x0 = _mm512_loadu_si512(x + o), x1 = _mm512_loadu_si512(x + o + 16),
                  x2 = _mm512_loadu_si512(x + o + 32);
    const uint32_t* kt = k + (n & 31) * 8;
#pragma GCC unroll 8
    for (int j = 0; j < 8; ++j) {
      const __m512i wv = _mm512_set1_epi32(static_cast<int>(kt[j]));
      acc[3 * j] = dp(acc[3 * j], x0, wv);
      acc[3 * j + 1] = dp(acc[3 * j + 1], x1, wv);
      acc[3 * j + 2] = dp(acc[3 * j + 2], x2, wv);
    }
  }
  return sum_accumulators(acc);
}
}  // namespace

double dp_registers(long steps) {
  __m512 acc[24];
  for (auto& a : acc) a = _mm512_setzero_ps();
  const __m512i a = _mm512_set1_epi32(0x3c003c00), b = _mm512_set1_epi32(0x3c003c00);
  for (long n = 0; n < steps; ++n) {
#pragma GCC unroll 24
    for (int i = 0; i < 24; ++i) acc[i] = dp(acc[i], a, b);
  }
  return sum_accumulators(acc);
}
double dp_direct_mix(long steps) { return direct_mix<0>(steps); }
double dp_direct_mix_unaligned(long steps) { return direct_mix<4>(steps); }

}  // namespace rcac::bench
RCAC_REGION_END
RCAC_REGION_END
