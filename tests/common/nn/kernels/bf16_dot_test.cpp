// bf16_dot_test.cpp — the native family's conversions of floats to bf16 (bf16_dot.h: vcvtne2ps2bf16 and
// vcvtneps2bf16, with round_hi taking any vector that holds a denormal) give EmulatedDot's bits — round_hi's — on
// every float: every upper half with the lower halves that decide a rounding (0, 1, just below, at and just above
// the tie, all ones, and random ones), every denormal (alone and among normal lanes), and in Release builds every
// one of the 2^32 floats through the single-vector form. Built with -mavx512bf16; skips where the CPU lacks it.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <vector>

#include "common/nn/bf16.h"
#include "common/nn/kernels/bf16_dot.h"
#include "common/numpy_random.h"

namespace rcac::nn::bf16 {
namespace {

#if defined(__AVX512BF16__)
bool same(__m512i a, __m512i b) { return _mm512_cmpneq_epi32_mask(a, b) == 0; }
bool same(__m256i a, __m256i b) { return _mm256_cmpneq_epi16_mask(a, b) == 0; }

// The three conversions on the 32 floats x[0..31] (lo = x[0..15], hi = x[16..31]); the count of disagreements.
int disagreements(const uint32_t* x) {
  __m512 lo, hi;
  std::memcpy(&lo, x, 64);
  std::memcpy(&hi, x + 16, 64);
  return !same(NativeDot::pair(lo, hi), EmulatedDot::pair(lo, hi)) +
         !same(NativeDot::halves(lo, hi), EmulatedDot::halves(lo, hi)) +
         !same(NativeDot::half(lo), EmulatedDot::half(lo)) + !same(NativeDot::half(hi), EmulatedDot::half(hi));
}

// Runs the floats of `bits` through disagreements() 32 at a time (the tail padded with 1.0f).
int check_all(std::vector<uint32_t> bits) {
  while (bits.size() % 32) bits.push_back(0x3f800000u);
  int bad = 0;
  for (size_t i = 0; i < bits.size(); i += 32) bad += disagreements(bits.data() + i);
  return bad;
}
#endif

bool native_here() { return missing_isa().empty(); }

TEST(Bf16Conversions, NativeEqualsEmulatedOnEveryUpperHalfAndEveryRoundingCase) {
#if defined(__AVX512BF16__)
  if (!native_here()) GTEST_SKIP() << "this CPU lacks AVX512-BF16";
  NumpyRandomState rng(11);
  std::vector<uint32_t> lows{0x0000, 0x0001, 0x7ffe, 0x7fff, 0x8000, 0x8001, 0xffff};
  for (int k = 0; k < 3; ++k) lows.push_back(rng.next_uint32() & 0xffffu);
  std::vector<uint32_t> bits;
  for (uint32_t hi = 0; hi < 0x10000; ++hi)
    for (const uint32_t lo : lows) bits.push_back(hi << 16 | lo);  // includes ±0, ±Inf, every NaN class
  EXPECT_EQ(check_all(bits), 0);
#else
  GTEST_SKIP() << "built without -mavx512bf16";
#endif
}

TEST(Bf16Conversions, NativeEqualsEmulatedOnEveryDenormalAloneAndAmongNormals) {
#if defined(__AVX512BF16__)
  if (!native_here()) GTEST_SKIP() << "this CPU lacks AVX512-BF16";
  // Every denormal, both signs: in runs of 32 (whole vectors of denormals), then each of every 61st — and all that
  // round up to the smallest normal — as the one denormal lane among normal ones, at a lane that moves: the vectors
  // the fast path must hand to round_hi.
  alignas(64) uint32_t v[32];
  int bad = 0, n = 0, lane = 0;
  for (uint32_t s = 0; s < 2; ++s)
    for (uint32_t f = 1; f < 0x00800000u; ++f) {
      const uint32_t d = s << 31 | f;
      v[n++] = d;
      if (n == 32) bad += disagreements(v), n = 0;
      if (f % 61 == 0 || f >= 0x007f8000u) {
        alignas(64) uint32_t w[32];
        for (int l = 0; l < 32; ++l) w[l] = l == lane ? d : 0x3f800000u + static_cast<uint32_t>(l);
        bad += disagreements(w);
        lane = (lane + 1) % 32;
      }
    }
  while (n < 32) v[n++] = 0x3f800000u;
  bad += disagreements(v);
  EXPECT_EQ(bad, 0);
  // the case that needs the fallback: 0x007fffff rounds up to the smallest normal, 0x0080, under round_hi
  alignas(64) uint32_t x[32];
  for (auto& v : x) v = 0x007fffffu;
  __m512 f;
  std::memcpy(&f, x, 64);
  alignas(32) uint16_t out[16];
  _mm256_store_si256(reinterpret_cast<__m256i*>(out), NativeDot::half(f));
  EXPECT_EQ(out[0], 0x0080);
#else
  GTEST_SKIP() << "built without -mavx512bf16";
#endif
}

TEST(Bf16Conversions, NativeEqualsEmulatedOnEveryFloat) {
#if defined(__AVX512BF16__) && defined(NDEBUG)
  if (!native_here()) GTEST_SKIP() << "this CPU lacks AVX512-BF16";
  const __m512i step = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  uint64_t bad = 0;
  for (uint64_t base = 0; base < (uint64_t{1} << 32); base += 16) {
    const __m512 x = _mm512_castsi512_ps(_mm512_add_epi32(_mm512_set1_epi32(static_cast<int>(base)), step));
    bad += !same(NativeDot::half(x), EmulatedDot::half(x));
  }
  EXPECT_EQ(bad, 0u);
#else
  GTEST_SKIP() << "Release builds with -mavx512bf16 only (2^32 floats)";
#endif
}

}  // namespace
}  // namespace rcac::nn::bf16
