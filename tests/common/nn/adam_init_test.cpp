// adam_init_test.cpp — Adam against steps worked by hand, the soft update, and the initialisers' statistics
// (orthogonality, delta-orthogonal centre taps with gain √2, zero biases, LayerNorm ones).
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <vector>

#include "common/nn/adam.h"
#include "common/nn/init.h"
#include "common/nn/networks.h"

namespace rcac::nn {
namespace {

TEST(Adam, FirstStepsMatchValuesWorkedByHand) {
  // lr 0.1, β = (0.9, 0.999), ε = 1e-8, gradients (0.5, 0.1), (0.5, 0.1), (−0.25, −0.25):
  // step 1: m = 0.1g, v = 0.001g², c1 = 0.1, c2 = 0.001 → m̂ = g, √v̂ = |g| → p moves by lr·sign(g) (1 → 0.9)
  // step 2: the same gradient again → m̂ = g, √v̂ = |g| → another lr (0.9 → 0.8)
  // step 3 (p = 0.8, g = −0.25): m = 0.0855 − 0.025 = 0.0605, v = 0.999·0.00049975 + 0.001·0.0625 = 0.000561750,
  //   c1 = 0.271, c2 = 0.002997 → m̂ = 0.223247, √v̂ = 0.432940 → p = 0.8 − 0.1·0.515654 = 0.748435
  std::vector<double> p = {1.0, -2.0};
  Adam<double> adam(2, {0.1, 0.9, 0.999, 1e-8, 0.0});
  const std::vector<std::vector<double>> g = {{0.5, 0.1}, {0.5, 0.1}, {-0.25, -0.25}};
  const double expect0[3] = {0.900000002, 0.8000000040000006, 0.7484346646125172};
  const double expect1[3] = {-2.099999990000001, -2.199999980000001, -2.182426685201199};
  for (int t = 0; t < 3; ++t) {
    adam.step(p, g[t]);
    EXPECT_NEAR(p[0], expect0[t], 1e-12) << "step " << t + 1;
    EXPECT_NEAR(p[1], expect1[t], 1e-12) << "step " << t + 1;
  }
  EXPECT_EQ(adam.steps(), 3);
}

TEST(Adam, CoupledWeightDecayAddsLambdaTimesTheParameterToTheGradient) {
  // λ = 0.1, p = 1, g = 0.5: step 1 uses g' = 0.6 (→ 0.9, sign step); step 2 uses g' = 0.5 + 0.09 = 0.59:
  // m = 0.9·0.06 + 0.1·0.59 = 0.113, v = 0.999·0.00036 + 0.001·0.3481 = 0.00070774 → p = 0.8000473
  std::vector<double> p = {1.0};
  Adam<double> adam(1, {0.1, 0.9, 0.999, 1e-8, 0.1});
  const std::vector<double> g = {0.5};
  adam.step(p, g);
  EXPECT_NEAR(p[0], 0.9000000016666666, 1e-12);
  adam.step(p, g);
  EXPECT_NEAR(p[0], 0.8000473404883315, 1e-12);
}

TEST(Adam, FloatStepAgreesWithDouble) {
  std::vector<float> pf = {0.3f, -0.7f, 1.5f};
  std::vector<double> pd = {0.3f, -0.7f, 1.5f};
  Adam<float> af(3, {1e-3, 0.5, 0.999, 1e-8, 0.0});
  Adam<double> ad(3, {1e-3, 0.5, 0.999, 1e-8, 0.0});
  for (int t = 0; t < 10; ++t) {
    const std::vector<float> gf = {0.1f * t, -0.2f, 0.05f};
    const std::vector<double> gd(gf.begin(), gf.end());
    af.step(pf, gf);
    ad.step(pd, gd);
  }
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(pf[i], pd[i], 1e-6);
}

TEST(SoftUpdate, MovesTheTargetTauOfTheWayToTheSource) {
  std::vector<float> target = {1.0f, 0.0f}, source = {3.0f, -2.0f};
  soft_update<float>(target, source, 0.01);
  EXPECT_FLOAT_EQ(target[0], 1.02f);
  EXPECT_FLOAT_EQ(target[1], -0.02f);
  soft_update<float>(target, source, 1.0);
  EXPECT_EQ(target, source);
}

TEST(Init, OrthogonalRowsOrColumnsAreOrthonormalTimesGain) {
  NumpyRandomState rng(1);
  for (auto [rows, cols] : {std::pair{4, 9}, std::pair{9, 4}, std::pair{16, 16}}) {
    std::vector<double> w(rows * cols);
    orthogonal_init(w.data(), rows, cols, 2.0, rng);
    Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> m(w.data(), rows, cols);
    const Eigen::MatrixXd gram = rows <= cols ? Eigen::MatrixXd(m * m.transpose()) : Eigen::MatrixXd(m.transpose() * m);
    const int k = std::min(rows, cols);
    EXPECT_LT((gram - 4.0 * Eigen::MatrixXd::Identity(k, k)).cwiseAbs().maxCoeff(), 1e-12) << rows << "x" << cols;
  }
}

TEST(Init, OrthogonalDiffersBySeedAndRepeatsForTheSameSeed) {
  std::vector<float> a(32 * 50), b(32 * 50), c(32 * 50);
  NumpyRandomState r1(5), r2(5), r3(6);
  orthogonal_init(a.data(), 32, 50, 1.0, r1);
  orthogonal_init(b.data(), 32, 50, 1.0, r2);
  orthogonal_init(c.data(), 32, 50, 1.0, r3);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST(Init, EncoderConvsAreDeltaOrthogonalWithReluGainAndZeroBiases) {
  NetConfig cfg;
  cfg.max_batch = 1;
  Encoder<double> e(cfg);
  NumpyRandomState rng(2);
  e.init(rng);
  for (const auto& t : e.arena.tensors()) {
    const double* p = e.arena.param(&t - e.arena.tensors().data());
    if (t.name.ends_with(".b")) {
      for (size_t i = 0; i < t.size; ++i) ASSERT_EQ(p[i], 0.0) << t.name;
    } else if (t.name == "head.ln.g") {
      for (size_t i = 0; i < t.size; ++i) ASSERT_EQ(p[i], 1.0);
    } else if (t.name.rfind("conv", 0) == 0) {
      const int out = t.shape[0], in = t.shape[1];
      Eigen::MatrixXd centre(out, in);
      for (int o = 0; o < out; ++o)
        for (int i = 0; i < in; ++i) {
          for (int k = 0; k < 9; ++k) {
            if (k != 4) {
              ASSERT_EQ(p[(o * in + i) * 9 + k], 0.0) << t.name << ": only the centre tap may be non-zero";
            }
          }
          centre(o, i) = p[(o * in + i) * 9 + 4];
        }
      // out ≥ in (32×9 for conv0, 32×32 after): columns orthonormal times √2, so CᵀC = 2I.
      const Eigen::MatrixXd gram = centre.transpose() * centre;
      EXPECT_LT((gram - 2.0 * Eigen::MatrixXd::Identity(in, in)).cwiseAbs().maxCoeff(), 1e-12) << t.name;
    }
  }
}

}  // namespace
}  // namespace rcac::nn
