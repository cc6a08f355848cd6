// rae_loss_test.cpp — the RAE's 5-bit noisy target and the per-sample objective J_i (= r_cure) with its gradients, and
// the same objective over a stack's newest frame alone (a measurement that changes none of them).
#include "learner/rae_loss.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace rcac::learner {
namespace {

TEST(RaeTarget, QuantisesToFiveBitsAndAddsUniformNoiseBelowOneLevel) {
  const size_t n = 200000;
  std::vector<uint8_t> obs(n);
  for (size_t i = 0; i < n; ++i) obs[i] = static_cast<uint8_t>((i * 37) % 256);
  std::vector<float> t(n);
  rae_target(t.data(), obs.data(), n, 5, 7, 3);
  double noise_sum = 0;
  for (size_t i = 0; i < n; ++i) {
    const double base = std::floor(obs[i] / 8.0) / 32.0 - 0.5;
    const double noise = (t[i] - base) * 32.0;  // in units of one level: U[0, 1)
    ASSERT_GE(noise, -1e-5) << i;
    ASSERT_LT(noise, 1.0 + 1e-5) << i;
    noise_sum += noise;
  }
  EXPECT_NEAR(noise_sum / n, 0.5, 0.01);
}

TEST(RaeTarget, NoiseDependsOnSeedAndUpdateButNotOnCallOrder) {
  std::vector<uint8_t> obs(1000, 100);
  std::vector<float> a(1000), b(1000), c(1000), d(1000);
  rae_target(a.data(), obs.data(), 1000, 5, 1, 10);
  rae_target(c.data(), obs.data(), 1000, 5, 1, 11);
  rae_target(d.data(), obs.data(), 1000, 5, 2, 10);
  rae_target(b.data(), obs.data(), 1000, 5, 1, 10);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  EXPECT_NE(a, d);
}

TEST(RaeLoss, PerSampleObjectiveIsPixelMeanSquaredErrorPlusLatentPenalty) {
  const int B = 2, F = 3;
  const size_t P = 4;
  const std::vector<float> rec{0.1f, 0.2f, 0.3f, 0.4f, -0.1f, 0.0f, 0.5f, 0.2f};
  const std::vector<float> tgt{0.0f, 0.2f, 0.1f, 0.4f, 0.1f, 0.1f, 0.1f, 0.1f};
  const std::vector<float> z{1.0f, -2.0f, 0.5f, 0.0f, 3.0f, 1.0f};
  const double lz = 1e-2;
  std::vector<float> J(B), drec(B * P), dz(B * F);
  const double loss = rae_loss(J.data(), drec.data(), dz.data(), rec.data(), tgt.data(), z.data(), B, P, F, lz);
  const double j0 = (0.01 + 0 + 0.04 + 0) / 4 + lz * 0.5 * (1 + 4 + 0.25);
  const double j1 = (0.04 + 0.01 + 0.16 + 0.01) / 4 + lz * 0.5 * (0 + 9 + 1);
  EXPECT_NEAR(J[0], j0, 1e-7);
  EXPECT_NEAR(J[1], j1, 1e-7);
  EXPECT_NEAR(loss, (j0 + j1) / 2, 1e-7);
  // Gradient of mean_i J_i, written out: 2(ô − t)/(P·B) and λ_z·z/B.
  for (size_t k = 0; k < B * P; ++k) EXPECT_NEAR(drec[k], 2 * (rec[k] - tgt[k]) / (P * B), 1e-7);
  for (int k = 0; k < B * F; ++k) EXPECT_NEAR(dz[k], lz * z[k] / B, 1e-9);
  // And against central differences of the returned loss.
  for (size_t k = 0; k < B * P; ++k) {
    auto r = rec;
    std::vector<float> j(B), d1(B * P), d2(B * F);
    const float h = 1e-2f;
    r[k] += h;
    const double up = rae_loss(j.data(), d1.data(), d2.data(), r.data(), tgt.data(), z.data(), B, P, F, lz);
    r[k] -= 2 * h;
    const double dn = rae_loss(j.data(), d1.data(), d2.data(), r.data(), tgt.data(), z.data(), B, P, F, lz);
    EXPECT_NEAR(drec[k], (up - dn) / (2 * h), 1e-5) << k;
  }
}

TEST(RaeLoss, TheNewestFrameObjectiveIsTheLastPixelsMeanAndChangesNothingElse) {
  const int B = 2, F = 3;
  const size_t P = 6, from = 4;  // a "stack" of three 2-pixel frames: the newest is pixels 4 and 5
  const std::vector<float> rec{0.1f, 0.2f, 0.3f, 0.4f, 0.7f, -0.3f, -0.1f, 0.0f, 0.5f, 0.2f, 0.9f, 0.0f};
  const std::vector<float> tgt{0.0f, 0.2f, 0.1f, 0.4f, 0.1f, 0.1f, 0.1f, 0.1f, 0.1f, 0.1f, -0.2f, 0.3f};
  const std::vector<float> z{1.0f, -2.0f, 0.5f, 0.0f, 3.0f, 1.0f};
  const double lz = 1e-2;
  std::vector<float> J(B), drec(B * P), dz(B * F), J2(B), drec2(B * P), dz2(B * F), Jn(B);
  const double loss = rae_loss(J.data(), drec.data(), dz.data(), rec.data(), tgt.data(), z.data(), B, P, F, lz);
  const double loss2 = rae_loss(J2.data(), drec2.data(), dz2.data(), rec.data(), tgt.data(), z.data(), B, P, F, lz,
                                Jn.data(), from);
  EXPECT_EQ(loss, loss2);
  EXPECT_EQ(J, J2);
  EXPECT_EQ(drec, drec2);
  EXPECT_EQ(dz, dz2);
  EXPECT_NEAR(Jn[0], (0.36 + 0.16) / 2 + lz * 0.5 * (1 + 4 + 0.25), 1e-7);
  EXPECT_NEAR(Jn[1], (1.21 + 0.09) / 2 + lz * 0.5 * (0 + 9 + 1), 1e-7);
  rae_loss(J2.data(), drec2.data(), dz2.data(), rec.data(), tgt.data(), z.data(), B, P, F, lz, Jn.data(), 0);
  EXPECT_EQ(Jn, J);  // from 0: the newest "frame" is the whole stack
}

}  // namespace
}  // namespace rcac::learner
