// bf16_dot.h — the one bf16 multiply-add every dot-product kernel is written over: the CPU's vdpbf16ps
// (NativeDot, only in translation units built with -mavx512bf16) or the same arithmetic on AVX-512F FMAs over the
// widened halves (EmulatedDot), and the vector rounding of floats to bf16 (ties to even). Internal linkage only:
// the units that include it are built with different target flags and their copies must never be merged.
#pragma once

#if defined(__AVX512F__)
#include <immintrin.h>

#include <cstdint>

namespace rcac::nn::bf16 {
namespace {

// acc + a.hi·b.hi + a.lo·b.lo per 32-bit lane, in that order (the order of vdpbf16ps), on the widened halves.
// Products of two bf16 values are exact in float, so only the two additions round.
struct EmulatedDot {
  static __m512 dp(__m512 acc, __m512i a, __m512i b) {
    const __m512i hi = _mm512_set1_epi32(static_cast<int>(0xffff0000u));
    acc = _mm512_fmadd_ps(_mm512_castsi512_ps(_mm512_and_si512(a, hi)), _mm512_castsi512_ps(_mm512_and_si512(b, hi)),
                          acc);
    return _mm512_fmadd_ps(_mm512_castsi512_ps(_mm512_slli_epi32(a, 16)), _mm512_castsi512_ps(_mm512_slli_epi32(b, 16)),
                           acc);
  }
};

#if defined(__AVX512BF16__)
struct NativeDot {
  static __m512 dp(__m512 acc, __m512i a, __m512i b) {
    return _mm512_dpbf16_ps(acc, reinterpret_cast<__m512bh&>(a), reinterpret_cast<__m512bh&>(b));
  }
};
#endif

// Each lane of x rounded to bf16 (ties to even), in the upper 16 bits of its 32-bit lane; the lower 16 are zero.
// NaN stays a quiet NaN, as round_bits().
inline __m512i round_hi(__m512 x) {
  const __m512i u = _mm512_castps_si512(x);
  const __m512i lsb = _mm512_and_si512(_mm512_srli_epi32(u, 16), _mm512_set1_epi32(1));
  __m512i r = _mm512_add_epi32(u, _mm512_add_epi32(lsb, _mm512_set1_epi32(0x7fff)));
  r = _mm512_mask_mov_epi32(r, _mm512_cmp_ps_mask(x, x, _CMP_UNORD_Q), _mm512_or_si512(u, _mm512_set1_epi32(0x400000)));
  return _mm512_and_si512(r, _mm512_set1_epi32(static_cast<int>(0xffff0000u)));
}
}  // namespace
}  // namespace rcac::nn::bf16

#endif
