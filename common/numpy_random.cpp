// numpy_random.cpp — MT19937 and numpy's legacy distributions (randomkit's rk_double / rk_gauss).
// Must never reorder or skip a draw: callers rely on exactly numpy's sequence.
#include "common/numpy_random.h"

#include <cmath>

namespace rcac {

namespace {
constexpr int kShift = 397;
constexpr uint32_t kMatrixA = 0x9908b0dfU;
constexpr uint32_t kUpperMask = 0x80000000U;
constexpr uint32_t kLowerMask = 0x7fffffffU;
}  // namespace

void NumpyRandomState::reseed(uint32_t seed) {
  // init_genrand, as numpy's mt19937_seed does for an integer seed.
  s_.key[0] = seed;
  for (int i = 1; i < kStateSize; ++i) {
    const uint32_t prev = s_.key[i - 1];
    s_.key[i] = 1812433253U * (prev ^ (prev >> 30)) + static_cast<uint32_t>(i);
  }
  s_.pos = kStateSize;
  s_.has_gauss = false;
  s_.gauss = 0.0;
}

void NumpyRandomState::regenerate() {
  auto twist = [](uint32_t a, uint32_t b, uint32_t c) {
    const uint32_t y = (a & kUpperMask) | (b & kLowerMask);
    return c ^ (y >> 1) ^ ((y & 1U) ? kMatrixA : 0U);
  };
  auto& k = s_.key;
  int i = 0;
  for (; i < kStateSize - kShift; ++i) k[i] = twist(k[i], k[i + 1], k[i + kShift]);
  for (; i < kStateSize - 1; ++i) k[i] = twist(k[i], k[i + 1], k[i + kShift - kStateSize]);
  k[kStateSize - 1] = twist(k[kStateSize - 1], k[0], k[kShift - 1]);
  s_.pos = 0;
}

uint32_t NumpyRandomState::next_uint32() {
  if (s_.pos >= kStateSize) regenerate();
  uint32_t y = s_.key[s_.pos++];
  y ^= (y >> 11);
  y ^= (y << 7) & 0x9d2c5680U;
  y ^= (y << 15) & 0xefc60000U;
  y ^= (y >> 18);
  return y;
}

double NumpyRandomState::random_sample() {
  const uint32_t a = next_uint32() >> 5;
  const uint32_t b = next_uint32() >> 6;
  return (a * 67108864.0 + b) / 9007199254740992.0;
}

double NumpyRandomState::uniform(double low, double high) { return low + (high - low) * random_sample(); }

double NumpyRandomState::randn() {
  if (s_.has_gauss) {
    s_.has_gauss = false;
    const double cached = s_.gauss;
    s_.gauss = 0.0;
    return cached;
  }
  double x1, x2, r2;
  do {
    x1 = 2.0 * random_sample() - 1.0;
    x2 = 2.0 * random_sample() - 1.0;
    r2 = x1 * x1 + x2 * x2;
  } while (r2 >= 1.0 || r2 == 0.0);
  const double f = std::sqrt(-2.0 * std::log(r2) / r2);
  s_.gauss = f * x1;
  s_.has_gauss = true;
  return f * x2;
}

}  // namespace rcac
