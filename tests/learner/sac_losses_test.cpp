// sac_losses_test.cpp — the SAC loss formulas against hand-worked values and their gradients against central
// differences (the formulas are computed in float, so the check uses a float-sized step and tolerance).
#include "learner/sac_losses.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace rcac::learner {
namespace {

TEST(SacLosses, CriticTargetIsRewardPlusDiscountedSoftMinimum) {
  const std::vector<float> r{1.0f, -0.5f}, q1{2.0f, 3.0f}, q2{2.5f, 1.0f}, lp{-1.0f, 0.5f};
  std::vector<float> y(2);
  critic_targets(y.data(), r.data(), q1.data(), q2.data(), lp.data(), 0.1, 0.99, 2);
  EXPECT_NEAR(y[0], 1.0 + 0.99 * (2.0 - 0.1 * -1.0), 1e-6);  // min picks Q̄1
  EXPECT_NEAR(y[1], -0.5 + 0.99 * (1.0 - 0.1 * 0.5), 1e-6);  // min picks Q̄2
}

TEST(SacLosses, CriticLossIsTheSumOfTwoMeanSquaredErrorsWithTheirGradients) {
  const std::vector<float> q1{1.0f, 2.0f, 0.0f}, q2{0.0f, 2.5f, -1.0f}, y{0.5f, 2.0f, 1.0f};
  std::vector<float> d1(3), d2(3);
  const double l = critic_loss(d1.data(), d2.data(), q1.data(), q2.data(), y.data(), 3);
  EXPECT_NEAR(l, (0.25 + 0 + 1) / 3.0 + (0.25 + 0.25 + 4) / 3.0, 1e-6);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(d1[i], 2 * (q1[i] - y[i]) / 3.0, 1e-6);
    EXPECT_NEAR(d2[i], 2 * (q2[i] - y[i]) / 3.0, 1e-6);
  }
}

TEST(SacLosses, ActorLossSendsTheGradientToTheSmallerHeadAndSplitsTies) {
  const std::vector<float> q1{1.0f, 3.0f, 2.0f}, q2{2.0f, 1.0f, 2.0f}, lp{-1.0f, 0.0f, 2.0f};
  std::vector<float> d1(3), d2(3), dlp(3);
  const double alpha = 0.2;
  const double l = actor_loss(d1.data(), d2.data(), dlp.data(), q1.data(), q2.data(), lp.data(), alpha, 3);
  EXPECT_NEAR(l, ((0.2 * -1 - 1) + (0 - 1) + (0.4 - 2)) / 3.0, 1e-6);
  EXPECT_FLOAT_EQ(d1[0], -1.0f / 3);
  EXPECT_FLOAT_EQ(d2[0], 0.0f);
  EXPECT_FLOAT_EQ(d1[1], 0.0f);
  EXPECT_FLOAT_EQ(d2[1], -1.0f / 3);
  EXPECT_FLOAT_EQ(d1[2], -0.5f / 3);
  EXPECT_FLOAT_EQ(d2[2], -0.5f / 3);
  for (float g : dlp) EXPECT_FLOAT_EQ(g, 0.2f / 3);
}

TEST(SacLosses, AlphaLossGradientOnLogAlphaMatchesFiniteDifferences) {
  const std::vector<float> lp{-0.5f, 1.5f, 0.25f, -2.0f};
  const double H = -2.0;  // −|A| for |A| = 2
  for (double log_alpha : {std::log(0.1), 0.3, -4.0}) {
    double g = 0;
    const double l = alpha_loss(&g, lp.data(), std::exp(log_alpha), H, 4);
    const double mean = (0.5 - 1.5 - 0.25 + 2.0) / 4 - H;  // mean(−log π − H̄)
    EXPECT_NEAR(l, std::exp(log_alpha) * mean, 1e-9);
    double unused = 0;
    const double h = 1e-6;
    const double num = (alpha_loss(&unused, lp.data(), std::exp(log_alpha + h), H, 4) -
                        alpha_loss(&unused, lp.data(), std::exp(log_alpha - h), H, 4)) / (2 * h);
    EXPECT_NEAR(g, num, 1e-8 * std::max(1.0, std::abs(num)));
  }
}

TEST(SacLosses, MeanMinQ) {
  const std::vector<float> q1{1.0f, 5.0f}, q2{2.0f, 3.0f};
  EXPECT_DOUBLE_EQ(mean_min_q(q1.data(), q2.data(), 2), 2.0);
}

}  // namespace
}  // namespace rcac::learner
