// winograd_tiles_test.cpp — the scalar models behind `rcac-bench winograd-error` (tools/bench/winograd_tiles.h):
// the Cook–Toom transforms are exact for every tile (double arithmetic gives the direct correlation), and the float
// models compute what rcac's bf16 kernels compute (the direct kernel and the F(2×2, 3×3) Winograd variant, same
// operands), so the table's errors for the larger tiles are those a kernel of that tile would have.
#include "tools/bench/winograd_tiles.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "common/nn/accuracy.h"
#include "common/nn/bf16.h"
#include "common/nn/conv2d.h"
#include "common/nn/kernels/conv3x3_avx512.h"
#include "common/numpy_random.h"

namespace rcac::bench {
namespace {

std::vector<double> randn(size_t n, NumpyRandomState& rng, double scale = 1.0, bool relu = false) {
  std::vector<double> v(n);
  for (double& x : v) x = relu ? std::max(rng.randn(), 0.0) * scale : rng.randn() * scale;
  return v;
}

TEST(WinogradTiles, EveryTileIsExactInDouble) {
  NumpyRandomState rng(5);
  const int I = 3, H = 13, W = 11, O = 2;  // output 11×9: every tile size leaves partial tiles
  const auto x = randn(static_cast<size_t>(I) * H * W, rng), w = randn(static_cast<size_t>(O) * I * 9, rng);
  const auto ref = direct_correlate(x.data(), w.data(), I, H, W, O, false);
  double scale = 0;
  for (const double v : ref) scale = std::max(scale, std::abs(v));
  for (const int m : {2, 4, 6, 8}) {
    const auto y = winograd_correlate(x.data(), w.data(), I, H, W, O, m, false);
    ASSERT_EQ(y.size(), ref.size());
    double worst = 0;
    for (size_t i = 0; i < y.size(); ++i) worst = std::max(worst, std::abs(y[i] - ref[i]));
    EXPECT_LT(worst, 1e-12 * scale) << "F(" << m << "x" << m << ",3x3)";
  }
  EXPECT_THROW(winograd_transforms(3), std::invalid_argument);
}

// Lavin & Gray's F(2, 3), up to signs: row r of Bᵀ may flip with row r of G or with column r of Aᵀ.
TEST(WinogradTiles, TheF2TransformsAreTheTextbookOnesUpToSigns) {
  const WinogradTransforms t = winograd_transforms(2);
  const double Bt[16] = {1, 0, -1, 0, 0, 1, 1, 0, 0, -1, 1, 0, 0, 1, 0, -1};
  const double G[12] = {1, 0, 0, .5, .5, .5, .5, -.5, .5, 0, 0, 1};
  const double At[8] = {1, 1, 1, 0, 0, 1, -1, -1};
  const auto sign_of = [](const double* v, int n, int step) {  // the sign of the first nonzero entry
    for (int i = 0; i < n; ++i)
      if (v[i * step] != 0) return v[i * step] < 0 ? -1.0 : 1.0;
    return 1.0;
  };
  for (int r = 0; r < 4; ++r) {
    const double sb = sign_of(&t.Bt[r * 4], 4, 1) * sign_of(&Bt[r * 4], 4, 1);
    const double sg = sign_of(&t.G[r * 3], 3, 1) * sign_of(&G[r * 3], 3, 1);
    const double sa = sign_of(&t.At[r], 2, 4) * sign_of(&At[r], 2, 4);
    EXPECT_EQ(sb * sg * sa, 1.0) << "row " << r << ": the signs change the product";
    for (int c = 0; c < 4; ++c) EXPECT_EQ(t.Bt[r * 4 + c], sb * Bt[r * 4 + c]) << "Bt " << r << "," << c;
    for (int c = 0; c < 3; ++c) EXPECT_EQ(t.G[r * 3 + c], sg * G[r * 3 + c]) << "G " << r << "," << c;
    for (int c = 0; c < 2; ++c) EXPECT_EQ(t.At[c * 4 + r], sa * At[c * 4 + r]) << "At " << c << "," << r;
  }
}

// The float models against the kernels themselves, on one layer of the bf16 test's shape.
TEST(WinogradTiles, TheFloatModelsComputeWhatTheBf16KernelsCompute) {
  if (!nn::avx512::kAvailable) GTEST_SKIP() << "built without AVX-512";
  NumpyRandomState rng(31);
  const int I = 32, H = 41, W = 41, O = 32, OH = H - 2, OW = W - 2;
  const auto xd = randn(static_cast<size_t>(I) * H * W, rng, 1.0, true);
  const auto wd = randn(static_cast<size_t>(O) * I * 9, rng, 1.0 / std::sqrt(9.0 * I));
  const std::vector<float> x(xd.begin(), xd.end()), w(wd.begin(), wd.end()), zero(O, 0.0f);
  const auto ref = direct_correlate(xd.data(), wd.data(), I, H, W, O, false);
  const nn::bf16::Variant saved = nn::bf16::variant();
  for (const nn::bf16::Variant v : {nn::bf16::Variant::kDirect, nn::bf16::Variant::kWinograd}) {
    SCOPED_TRACE(nn::bf16::variant_name(v));
    nn::bf16::set_variant(v);
    nn::Conv2dShape s{1, I, H, W, O, 1};
    s.bf16 = true;
    nn::Scratch<float> ws;
    std::vector<float> kernel(static_cast<size_t>(O) * OH * OW);
    nn::conv2d_forward(kernel.data(), x.data(), w.data(), zero.data(), s, ws);
    const auto model = v == nn::bf16::Variant::kDirect
                           ? direct_correlate(x.data(), w.data(), I, H, W, O, true)
                           : winograd_correlate(x.data(), w.data(), I, H, W, O, 2, true);
    const double e_kernel = nn::accuracy::err_over_rms(kernel, ref), e_model = nn::accuracy::err_over_rms(model, ref);
    std::vector<double> model_d(model.begin(), model.end());
    const double apart = nn::accuracy::err_over_rms(kernel, model_d);
    std::printf("[%s] kernel err/rms %.5f, model %.5f, kernel − model %.2e of the RMS\n",
                nn::bf16::variant_name(v), e_kernel, e_model, apart);
    // Same rounded operands, fp32 sums in other orders (measured 1.3e-6 and 6.6e-7 of the RMS apart; one operand
    // rounded the other way moves an output by ≈ 1e-4 of it): far closer than either is to the reference.
    EXPECT_LT(apart, 1e-4);
    EXPECT_NEAR(e_model, e_kernel, 0.1 * e_kernel);
  }
  nn::bf16::set_variant(saved);
}

}  // namespace
}  // namespace rcac::bench
