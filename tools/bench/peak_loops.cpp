// peak_loops.cpp — the fp32 loops of peak_loops.h and the list of all loops (the bf16 ones live in
// peak_loops_bf16.cpp). The loops are AVX-512 code inside a region (common/nn/kernels/avx512_target.h) whatever the
// build's -march, listed only where this CPU has AVX-512 (and, for the bf16 ones, AVX512-BF16). Benchmarks only.
#include "tools/bench/peak_loops.h"

#include <immintrin.h>

#include "common/nn/kernels/avx512_target.h"
#include "common/nn/kernels/conv3x3_avx512.h"

namespace rcac::bench {

#if defined(RCAC_KERNELS_AVX512) && defined(RCAC_BENCH_BF16_LOOPS)
double dp_registers(long steps);
double dp_direct_mix(long steps);
double dp_direct_mix_unaligned(long steps);
#endif

#if defined(RCAC_KERNELS_AVX512)
RCAC_AVX512_BEGIN
}  // namespace rcac::bench
#include "tools/bench/accumulator_sum.h"
namespace rcac::bench {
namespace {
// 24 chains of FMAs on registers: acc = acc·a + b.
double fma_registers(long steps) {
  __m512 acc[24];
  for (int i = 0; i < 24; ++i) acc[i] = _mm512_set1_ps(1e-3f * static_cast<float>(i));
  const __m512 a = _mm512_set1_ps(0.999999f), b = _mm512_set1_ps(1e-7f);
  for (long n = 0; n < steps; ++n) {
#pragma GCC unroll 24
    for (int i = 0; i < 24; ++i) acc[i] = _mm512_fmadd_ps(acc[i], a, b);
  }
  return sum_accumulators(acc);
}
}  // namespace
RCAC_REGION_END
#endif

std::vector<PeakLoop> peak_loops() {
  std::vector<PeakLoop> v;
#if defined(RCAC_KERNELS_AVX512)
  if (!nn::avx512::available()) return v;
  v.push_back({"fp32 FMA, registers only (24 accumulators)", "vfmadd231ps", 24.0 * 16 * 2, false, fma_registers});
#if defined(RCAC_BENCH_BF16_LOOPS)
  v.push_back({"bf16 dot product, registers only (24 accumulators)", "vdpbf16ps", 24.0 * 32 * 2, true, dp_registers});
  v.push_back({"bf16 dot product fed as the direct conv kernel: 3 vector loads + 8 broadcasts per 24, from L1",
               "vdpbf16ps", 24.0 * 32 * 2, true, dp_direct_mix});
  v.push_back({"the same, its vector loads across cache lines (as at most output positions)", "vdpbf16ps",
               24.0 * 32 * 2, true, dp_direct_mix_unaligned});
#endif
#endif
  return v;
}

}  // namespace rcac::bench
