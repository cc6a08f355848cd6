// rae_loss.cpp — RAE target and objective, OpenMP over samples (each sample's sum is serial, so results do not
// depend on the thread count). The noise generator is SplitMix64 on a counter, 2 draws of 24 bits per call.
#include "learner/rae_loss.h"

#include <cmath>

namespace rcac::learner {

namespace {
inline uint64_t splitmix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}
}  // namespace

void rae_target(float* target, const uint8_t* obs, size_t n, int bits, uint64_t seed, uint64_t update, size_t first) {
  const float levels = static_cast<float>(1 << bits);
  const int shift = 8 - bits;
  const float inv = 1.0f / levels, u_scale = inv / 16777216.0f;  // 24-bit uniform in [0, 1) / 2^bits
  const uint64_t base = splitmix64(seed * 0x2545F4914F6CDD1DULL ^ splitmix64(update)) + first / 2;
  const int64_t pairs = static_cast<int64_t>((n + 1) / 2);
#pragma omp parallel for schedule(static)
  for (int64_t p = 0; p < pairs; ++p) {
    const uint64_t r = splitmix64(base + static_cast<uint64_t>(p));
    for (int k = 0; k < 2; ++k) {
      const size_t i = 2 * static_cast<size_t>(p) + k;
      if (i >= n) break;
      const uint32_t u = static_cast<uint32_t>(r >> (k ? 40 : 8)) & 0xFFFFFFu;
      target[i] = static_cast<float>(obs[i] >> shift) * inv + static_cast<float>(u) * u_scale - 0.5f;
    }
  }
}

double rae_loss(float* J, float* drec, float* dz, const float* rec, const float* target, const float* z, int B,
                size_t P, int F, double lambda_z, float* J_newest, size_t newest_from) {
  const size_t split = J_newest ? newest_from : P;  // J's sum runs over [0, split) then [split, P): the same order
  const float g = 2.0f / (static_cast<float>(P) * static_cast<float>(B));
#pragma omp parallel for schedule(static)
  for (int i = 0; i < B; ++i) {
    const float* r = rec + i * P;
    const float* t = target + i * P;
    float* d = drec + i * P;
    double s = 0, s_new = 0;
    for (size_t p = 0; p < split; ++p) {
      const float e = r[p] - t[p];
      s += static_cast<double>(e) * e;
      d[p] = g * e;
    }
    for (size_t p = split; p < P; ++p) {
      const float e = r[p] - t[p];
      const double e2 = static_cast<double>(e) * e;
      s += e2, s_new += e2;
      d[p] = g * e;
    }
    double zz = 0;
    for (int f = 0; f < F; ++f) {
      const float zf = z[static_cast<size_t>(i) * F + f];
      zz += static_cast<double>(zf) * zf;
      dz[static_cast<size_t>(i) * F + f] = static_cast<float>(lambda_z / B) * zf;
    }
    J[i] = static_cast<float>(s / static_cast<double>(P) + lambda_z * 0.5 * zz);
    if (J_newest) J_newest[i] = split == 0 ? J[i] : static_cast<float>(s_new / static_cast<double>(P - split) + lambda_z * 0.5 * zz);
  }
  double mean = 0;
  for (int i = 0; i < B; ++i) mean += J[i];
  return mean / B;
}

}  // namespace rcac::learner
