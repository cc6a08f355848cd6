// bf16_dot.h — the bf16 arithmetic every dot-product kernel is written over, one struct per family: the
// multiply-add (the CPU's vdpbf16ps in NativeDot, only in translation units whose region adds AVX512-BF16; the same
// arithmetic on AVX-512F FMAs over the widened halves in EmulatedDot) and the rounding of float vectors to bf16 that
// feeds it (round_hi's bits in both families; NativeDot reaches them with the CPU's vcvtne2ps2bf16). Internal
// linkage only: the units that include it are built with different target flags and their copies must never be
// merged. Never changes a bit between families: NativeDot's conversions equal EmulatedDot's on every input.
#pragma once

#include "common/nn/kernels/avx512_target.h"

#if defined(RCAC_KERNELS_AVX512)
#include <immintrin.h>

#include <cstdint>

RCAC_AVX512_BEGIN

namespace rcac::nn::bf16 {
namespace {

// Each lane of x rounded to bf16 (ties to even), in the upper 16 bits of its 32-bit lane; the lower 16 are zero.
// NaN stays a quiet NaN, as round_bits().
inline __m512i round_hi(__m512 x) {
  const __m512i u = _mm512_castps_si512(x);
  const __m512i lsb = _mm512_and_si512(_mm512_srli_epi32(u, 16), _mm512_set1_epi32(1));
  __m512i r = _mm512_add_epi32(u, _mm512_add_epi32(lsb, _mm512_set1_epi32(0x7fff)));
  r = _mm512_mask_mov_epi32(r, _mm512_cmp_ps_mask(x, x, _CMP_UNORD_Q), _mm512_or_si512(u, _mm512_set1_epi32(0x400000)));
  return _mm512_and_si512(r, _mm512_set1_epi32(static_cast<int>(0xffff0000u)));
}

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
  // The 16 words (bf16(lo[j]) in the low half, bf16(hi[j]) in the high half).
  static __m512i pair(__m512 lo, __m512 hi) {
    return _mm512_or_si512(_mm512_srli_epi32(round_hi(lo), 16), round_hi(hi));
  }
  // The 16 values of x as bf16, in order.
  static __m256i half(__m512 x) { return _mm512_cvtepi32_epi16(_mm512_srli_epi32(round_hi(x), 16)); }
  // The 32 values of a then b as bf16, in order (word q: a[2q], a[2q+1], then b's).
  static __m512i halves(__m512 a, __m512 b) {
    return _mm512_inserti64x4(_mm512_castsi256_si512(half(a)), half(b), 1);
  }
};

#if defined(RCAC_BF16_NATIVE_CODE)  // a native unit (its region adds AVX512-BF16)
struct NativeDot {
  static __m512 dp(__m512 acc, __m512i a, __m512i b) {
    return _mm512_dpbf16_ps(acc, reinterpret_cast<__m512bh&>(a), reinterpret_cast<__m512bh&>(b));
  }
  // EmulatedDot's conversions in one or two instructions. On every normal float, ±0, ±Inf and NaN vcvtne(2)ps2bf16
  // gives round_hi's bits (to nearest even, NaN made quiet); a float denormal it treats as zero, where round_hi
  // rounds it (to a bf16 denormal, or up to the smallest normal from 0x007f8000 on); so any vector holding a
  // denormal — none in a run, whose threads flush them (parallel.h) — takes round_hi. bf16_dot_test checks the
  // equality of all four conversions on every float.
  static __mmask16 denormals(__m512 x) {  // exponent field 0, fraction not: AVX-512F's tests (fpclass needs DQ)
    const __m512i u = _mm512_castps_si512(x);
    return _mm512_mask_test_epi32_mask(_mm512_testn_epi32_mask(u, _mm512_set1_epi32(0x7f800000)), u,
                                       _mm512_set1_epi32(0x007fffff));
  }
  static bool any_denormal(__m512 a, __m512 b) { return (denormals(a) | denormals(b)) != 0; }
  static __m512i pair(__m512 lo, __m512 hi) {
    if (__builtin_expect(any_denormal(lo, hi), 0)) return EmulatedDot::pair(lo, hi);
    // cvtne2ps(hi, lo): 16-bit words 0…15 from lo, 16…31 from hi; word 2j ← j, word 2j+1 ← 16 + j
    const __m512i interleave = _mm512_setr_epi32(0x00100000, 0x00110001, 0x00120002, 0x00130003, 0x00140004,
                                                 0x00150005, 0x00160006, 0x00170007, 0x00180008, 0x00190009,
                                                 0x001a000a, 0x001b000b, 0x001c000c, 0x001d000d, 0x001e000e,
                                                 0x001f000f);
    const __m512bh h = _mm512_cvtne2ps_pbh(hi, lo);
    return _mm512_permutexvar_epi16(interleave, reinterpret_cast<const __m512i&>(h));
  }
  static __m256i half(__m512 x) {
    if (__builtin_expect(denormals(x) != 0, 0)) return EmulatedDot::half(x);
    const __m256bh h = _mm512_cvtneps_pbh(x);
    return reinterpret_cast<const __m256i&>(h);
  }
  static __m512i halves(__m512 a, __m512 b) {
    if (__builtin_expect(any_denormal(a, b), 0)) return EmulatedDot::halves(a, b);
    const __m512bh h = _mm512_cvtne2ps_pbh(b, a);
    return reinterpret_cast<const __m512i&>(h);
  }
};
#endif

}  // namespace
}  // namespace rcac::nn::bf16

RCAC_REGION_END
#endif
