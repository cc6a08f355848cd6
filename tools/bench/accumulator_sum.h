// accumulator_sum.h — the one reduction the peak loops end with (peak_loops.cpp and peak_loops_bf16.cpp): their 24
// vector accumulators summed into a double that the caller returns, so the compiler must run the loop. Included
// only inside an AVX-512 region (common/nn/kernels/avx512_target.h), after <immintrin.h>; internal linkage only, so
// no copy of it is ever merged with code outside a region. Benchmarks only.
#pragma once

#if defined(RCAC_KERNELS_AVX512)
namespace rcac::bench {
namespace {

inline double sum_accumulators(const __m512 (&acc)[24]) {
  __m512 s = acc[0];
  for (int i = 1; i < 24; ++i) s = _mm512_add_ps(s, acc[i]);
  alignas(64) float lanes[16];
  _mm512_store_ps(lanes, s);
  double sum = 0;
  for (float v : lanes) sum += v;
  return sum;
}

}  // namespace
}  // namespace rcac::bench

#endif
