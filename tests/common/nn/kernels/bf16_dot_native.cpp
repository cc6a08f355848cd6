// bf16_dot_native.cpp — the native family's conversions (bf16_dot.h's NativeDot) beside the emulated ones, for
// bf16_dot_test.cpp. Compiled for AVX512-BF16 inside a region (avx512_target.h), as the library's native units are:
// bf16_dot_test.cpp calls it only after bf16::missing_isa() said the CPU runs it.
#include <immintrin.h>

#include <cstdint>
#include <cstring>

#include "common/nn/kernels/avx512_target.h"

// GCC 12 reports the `_mm512_undefined_*` placeholders inside its own intrinsics (here inlined into a comparison of
// both families) as uninitialised; the library's units see the same code without the comparison.
#pragma GCC diagnostic ignored "-Wuninitialized"
#define RCAC_BF16_NATIVE_CODE 1
RCAC_AVX512_BEGIN
RCAC_BF16_BEGIN
#include "common/nn/kernels/bf16_dot.h"

namespace rcac::nn::bf16::test {
namespace {
template <class V>
bool same(const V& a, const V& b) {
  return std::memcmp(&a, &b, sizeof(V)) == 0;
}
// The four conversions (pair, halves, half of each) of lo and hi; how many disagree with the emulated family.
int disagreements(__m512 lo, __m512 hi) {
  return !same(NativeDot::pair(lo, hi), EmulatedDot::pair(lo, hi)) +
         !same(NativeDot::halves(lo, hi), EmulatedDot::halves(lo, hi)) +
         !same(NativeDot::half(lo), EmulatedDot::half(lo)) + !same(NativeDot::half(hi), EmulatedDot::half(hi));
}
}  // namespace

int disagreements32(const uint32_t* x) {
  __m512 lo, hi;
  std::memcpy(&lo, x, 64);
  std::memcpy(&hi, x + 16, 64);
  return disagreements(lo, hi);
}

uint64_t every_float_disagreements() {
  const __m512i step = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  uint64_t bad = 0;
  for (uint64_t base = 0; base < (uint64_t{1} << 32); base += 16) {
    const __m512i u = _mm512_add_epi32(_mm512_set1_epi32(static_cast<int>(base)), step);
    // every float as lo; as hi, every float again (a rotation of the bits is a bijection) beside another one
    bad += disagreements(_mm512_castsi512_ps(u), _mm512_castsi512_ps(_mm512_ror_epi32(u, 13)));
  }
  return bad;
}

uint16_t native_half(uint32_t bits) {
  __m512 x;
  const uint32_t v[16] = {bits, bits, bits, bits, bits, bits, bits, bits,
                          bits, bits, bits, bits, bits, bits, bits, bits};
  std::memcpy(&x, v, 64);
  const __m256i h = NativeDot::half(x);
  uint16_t out[16];
  std::memcpy(out, &h, sizeof out);
  return out[0];
}

}  // namespace rcac::nn::bf16::test

RCAC_REGION_END
RCAC_REGION_END
