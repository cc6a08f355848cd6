// bf16_dot_test.cpp — the native family's conversions of floats to bf16 (bf16_dot.h: vcvtne2ps2bf16 and
// vcvtneps2bf16, with the integer rounding round_hi taking any vector that holds a denormal) give EmulatedDot's bits
// on every float: every upper half with the lower halves that decide a rounding (0, 1, just below, at and just
// above the tie, all ones, and random ones), every denormal (alone and among normal lanes), and in Release builds
// each of the 2^32 floats through all four conversions (pair, halves, and half of each operand). The native side
// lives in bf16_dot_native.cpp (built with -mavx512bf16); skips where it was not built or the CPU lacks the ISA.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "common/nn/bf16.h"
#include "common/numpy_random.h"

#if defined(RCAC_BF16_DOT_NATIVE)
namespace rcac::nn::bf16::test {  // bf16_dot_native.cpp
int disagreements32(const uint32_t* x);
uint64_t every_float_disagreements();
uint16_t native_half(uint32_t bits);
}  // namespace rcac::nn::bf16::test
#endif

namespace rcac::nn::bf16 {
namespace {

#define RCAC_NEEDS_NATIVE()                                                              \
  do {                                                                                   \
    if (!missing_isa().empty()) GTEST_SKIP() << "no native bf16 here: " << missing_isa(); \
  } while (0)

#if defined(RCAC_BF16_DOT_NATIVE)
// Runs the floats of `bits` through the conversions 32 at a time (the tail padded with 1.0f).
int check_all(std::vector<uint32_t> bits) {
  while (bits.size() % 32) bits.push_back(0x3f800000u);
  int bad = 0;
  for (size_t i = 0; i < bits.size(); i += 32) bad += test::disagreements32(bits.data() + i);
  return bad;
}
#endif

TEST(Bf16Conversions, NativeEqualsEmulatedOnEveryUpperHalfAndEveryRoundingCase) {
#if defined(RCAC_BF16_DOT_NATIVE)
  RCAC_NEEDS_NATIVE();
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
#if defined(RCAC_BF16_DOT_NATIVE)
  RCAC_NEEDS_NATIVE();
  // Every denormal, both signs: in runs of 32 (whole vectors of denormals), then each of every 61st — and all that
  // round up to the smallest normal — as the one denormal lane among normal ones, at a lane that moves: the vectors
  // the fast path must hand to round_hi.
  uint32_t run[32];
  int bad = 0, n = 0, lane = 0;
  for (uint32_t s = 0; s < 2; ++s)
    for (uint32_t f = 1; f < 0x00800000u; ++f) {
      const uint32_t d = s << 31 | f;
      run[n++] = d;
      if (n == 32) bad += test::disagreements32(run), n = 0;
      if (f % 61 == 0 || f >= 0x007f8000u) {
        uint32_t mixed[32];
        for (int l = 0; l < 32; ++l) mixed[l] = l == lane ? d : 0x3f800000u + static_cast<uint32_t>(l);
        bad += test::disagreements32(mixed);
        lane = (lane + 1) % 32;
      }
    }
  while (n < 32) run[n++] = 0x3f800000u;
  bad += test::disagreements32(run);
  EXPECT_EQ(bad, 0);
  // the case that needs the fallback: 0x007fffff rounds up to the smallest normal, 0x0080 (the instruction alone: 0)
  EXPECT_EQ(test::native_half(0x007fffffu), 0x0080);
  EXPECT_EQ(test::native_half(0x807fffffu), 0x8080);
#else
  GTEST_SKIP() << "built without -mavx512bf16";
#endif
}

TEST(Bf16Conversions, NativeEqualsEmulatedOnEveryFloat) {
#if defined(RCAC_BF16_DOT_NATIVE) && defined(NDEBUG)
  RCAC_NEEDS_NATIVE();
  EXPECT_EQ(test::every_float_disagreements(), 0u);
#else
  GTEST_SKIP() << "Release builds with -mavx512bf16 only (2^32 floats)";
#endif
}

}  // namespace
}  // namespace rcac::nn::bf16
