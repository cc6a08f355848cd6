// winograd_tiles_test.cpp — the scalar models behind `rcac-bench winograd-error` (tools/bench/winograd_tiles.h):
// the Cook–Toom transforms are exact for every tile (double arithmetic gives the direct correlation) and are the
// textbook ones for F(2, 3); the float models compute what rcac's bf16 kernels compute (the direct kernel and the
// F(2×2, 3×3) Winograd variant, as a conv and as the padded deconv); each split scheme splits the operand it names;
// bad shapes are refused. The larger tiles have no kernel to compare with: their rows are the model's.
#include "tools/bench/winograd_tiles.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <vector>

#include "common/nn/accuracy.h"
#include "common/nn/bf16.h"
#include "common/nn/conv2d.h"
#include "common/nn/conv_transpose2d.h"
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
  for (int m = 2; m <= 8; ++m) {
    const auto y = winograd_correlate(x.data(), w.data(), I, H, W, O, m, Rounding::kNone);
    ASSERT_EQ(y.size(), ref.size());
    double worst = 0;
    for (size_t i = 0; i < y.size(); ++i) worst = std::max(worst, std::abs(y[i] - ref[i]));
    EXPECT_LT(worst, 1e-12 * scale) << "F(" << m << "x" << m << ",3x3)";
  }
  EXPECT_THROW(winograd_transforms(1), std::invalid_argument);
  EXPECT_THROW(winograd_transforms(9), std::invalid_argument);
  EXPECT_THROW(winograd_correlate(x.data(), w.data(), I, 2, W, O, 2, Rounding::kNone), std::invalid_argument);
  EXPECT_THROW(direct_correlate(x.data(), w.data(), I, H, 2, O, false), std::invalid_argument);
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

// The float models against the kernels themselves, on layers of the bf16 test's shape: the conv (valid
// correlation of the input) and the transposed conv (of the input zero-padded by 2, with the transposed, rotated
// kernel), each through the direct bf16 kernel and the F(2×2) Winograd variant.
void expect_models_match_kernels(bool transposed) {
  NumpyRandomState rng(31);
  const int C = 32, side = transposed ? 39 : 41, H = transposed ? side + 4 : side, W = H, OH = H - 2, OW = W - 2;
  const auto xd = randn(static_cast<size_t>(C) * side * side, rng, 1.0, true);
  const auto wd = randn(static_cast<size_t>(C) * C * 9, rng, 1.0 / std::sqrt(9.0 * C));
  const std::vector<float> x(xd.begin(), xd.end()), w(wd.begin(), wd.end()), zero(C, 0.0f);
  // What the models correlate: x itself, or x zero-padded by 2 with w'[o][i][t] = w[i][o][8 − t].
  std::vector<double> md(static_cast<size_t>(C) * H * W, 0.0), kd(wd.size());
  for (int c = 0; c < C; ++c)
    for (int y = 0; y < side; ++y)
      for (int xx = 0; xx < side; ++xx) {
        const int p = transposed ? 2 : 0;
        md[(static_cast<size_t>(c) * H + y + p) * W + xx + p] = xd[(static_cast<size_t>(c) * side + y) * side + xx];
      }
  for (int o = 0; o < C; ++o)
    for (int i = 0; i < C; ++i)
      for (int t = 0; t < 9; ++t)
        kd[(static_cast<size_t>(o) * C + i) * 9 + t] =
            transposed ? wd[(static_cast<size_t>(i) * C + o) * 9 + 8 - t] : wd[(static_cast<size_t>(o) * C + i) * 9 + t];
  const std::vector<float> mf(md.begin(), md.end()), kf(kd.begin(), kd.end());
  const auto ref = direct_correlate(md.data(), kd.data(), C, H, W, C, false);
  const nn::bf16::Variant saved = nn::bf16::variant();
  for (const nn::bf16::Variant v : {nn::bf16::Variant::kDirect, nn::bf16::Variant::kWinograd}) {
    SCOPED_TRACE(std::string(transposed ? "deconv " : "conv ") + nn::bf16::variant_name(v));
    nn::bf16::set_variant(v);
    nn::Scratch<float> ws;
    std::vector<float> kernel(static_cast<size_t>(C) * OH * OW);
    if (transposed) {
      nn::ConvTranspose2dShape s{1, C, side, side, C, 1, 0};
      s.bf16 = true;
      nn::conv_transpose2d_forward(kernel.data(), x.data(), w.data(), zero.data(), s, ws);
    } else {
      nn::Conv2dShape s{1, C, H, W, C, 1};
      s.bf16 = true;
      nn::conv2d_forward(kernel.data(), x.data(), w.data(), zero.data(), s, ws);
    }
    const auto model = v == nn::bf16::Variant::kDirect
                           ? direct_correlate(mf.data(), kf.data(), C, H, W, C, true)
                           : winograd_correlate(mf.data(), kf.data(), C, H, W, C, 2, Rounding::kBf16);
    const std::vector<double> model_d(model.begin(), model.end());
    const double e_kernel = nn::accuracy::err_over_rms(kernel, ref), apart = nn::accuracy::err_over_rms(kernel, model_d);
    // Outputs further apart than fp32 summation order explains: 1e-5 of the RMS.
    const double rms = nn::accuracy::rms(model_d);
    size_t far = 0;
    for (size_t i = 0; i < kernel.size(); ++i) far += std::abs(kernel[i] - model_d[i]) > 1e-5 * rms;
    std::printf("[%s %s] kernel err/rms %.5f, kernel − model %.2e of the RMS, %zu of %zu outputs past 1e-5\n",
                transposed ? "deconv" : "conv", nn::bf16::variant_name(v), e_kernel, apart, far, kernel.size());
    // The direct model rounds the same x and w and sums in another order (measured ≤ 1.4e-6 of the RMS apart), and
    // so does the Winograd model of the conv (6.6e-7). For the padded deconv the kernel's fp32 transforms run in
    // another order than the model's, so a transformed operand within a float ulp of a bf16 rounding boundary may
    // round the other way: a few outputs move by ≈ 1e-4 of the RMS (measured 2.0e-4). A model that did not round at
    // all would be ≈ 1e-2 away at most outputs.
    if (v == nn::bf16::Variant::kDirect || !transposed) {
      EXPECT_LT(apart, 1e-5);
    } else {
      EXPECT_LT(apart, 1e-3);
      EXPECT_LT(far, kernel.size() / 200) << "more than a few operands rounded the other way";  // measured 32 of 53 792
    }
  }
  nn::bf16::set_variant(saved);
}

TEST(WinogradTiles, TheFloatModelsComputeWhatTheBf16KernelsCompute) {
  if (!nn::avx512::available()) GTEST_SKIP() << "no AVX-512 kernels here (this build or this CPU)";
  expect_models_match_kernels(false);
  expect_models_match_kernels(true);
}

// Each scheme splits the operand it names. Inputs of small integers make every V = Bᵀ d B of F(2×2) an integer
// below 256, exact in bf16: splitting V then changes nothing (bit for bit), splitting U does.
TEST(WinogradTiles, EachSplitSchemeSplitsItsOwnOperand) {
  NumpyRandomState rng(7);
  const int I = 8, H = 18, W = 18, O = 4;
  std::vector<float> xi(static_cast<size_t>(I) * H * W);
  for (float& v : xi) v = static_cast<float>(static_cast<int>(std::abs(rng.randn()) * 3));  // 0, 1, 2, …
  const auto wd = randn(static_cast<size_t>(O) * I * 9, rng, 1.0 / std::sqrt(9.0 * I));
  const std::vector<float> w(wd.begin(), wd.end());
  const auto with = [&](Rounding r) { return winograd_correlate(xi.data(), w.data(), I, H, W, O, 2, r); };
  EXPECT_EQ(with(Rounding::kSplitV), with(Rounding::kBf16));
  EXPECT_NE(with(Rounding::kSplitU), with(Rounding::kBf16));
  EXPECT_EQ(with(Rounding::kSplitUV), with(Rounding::kSplitU));
  EXPECT_EQ(bf16_products(Rounding::kNone), 0);
  EXPECT_EQ(bf16_products(Rounding::kBf16), 1);
  EXPECT_EQ(bf16_products(Rounding::kSplitU), 2);
  EXPECT_EQ(bf16_products(Rounding::kSplitV), 2);
  EXPECT_EQ(bf16_products(Rounding::kSplitUV), 3);
}

// On real-valued inputs each split cuts the error of rounding once, both together to far below it.
TEST(WinogradTiles, SplittingTheOperandsCutsTheError) {
  NumpyRandomState rng(7);
  const int I = 16, H = 26, W = 26, O = 8;
  const auto xd = randn(static_cast<size_t>(I) * H * W, rng, 1.0, true);
  const auto wd = randn(static_cast<size_t>(O) * I * 9, rng, 1.0 / std::sqrt(9.0 * I));
  const std::vector<float> x(xd.begin(), xd.end()), w(wd.begin(), wd.end());
  const auto ref = direct_correlate(xd.data(), wd.data(), I, H, W, O, false);
  const auto err = [&](Rounding r) {
    return nn::accuracy::err_over_rms(winograd_correlate(x.data(), w.data(), I, H, W, O, 4, r), ref);
  };
  const double once = err(Rounding::kBf16), split_u = err(Rounding::kSplitU), split_v = err(Rounding::kSplitV),
               split_uv = err(Rounding::kSplitUV);
  std::printf("F(4x4) err/rms: once %.4g, U split %.4g, V split %.4g, both split %.3g\n", once, split_u, split_v,
              split_uv);
  EXPECT_LT(split_u, 0.95 * once);  // measured 0.87 of it
  EXPECT_LT(split_v, 0.95 * once);  // 0.69
  EXPECT_LT(split_uv, 0.01 * once);  // 0.002
  // On real-valued inputs V is not exact in bf16: splitting it changes the result.
  EXPECT_NE(winograd_correlate(x.data(), w.data(), I, H, W, O, 4, Rounding::kSplitV),
            winograd_correlate(x.data(), w.data(), I, H, W, O, 4, Rounding::kBf16));
  EXPECT_THROW(winograd_correlate(xd.data(), wd.data(), I, H, W, O, 4, Rounding::kBf16), std::invalid_argument);
}

}  // namespace
}  // namespace rcac::bench
