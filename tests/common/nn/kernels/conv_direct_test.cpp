// conv_direct_test.cpp — the float layers (which use the AVX-512 kernels: Winograd or direct for stride 1, direct
// on phase planes for stride 2) against the double layers (im2col + GEMM, verified by finite differences in
// layers_test.cpp): forward, input gradient and weight gradient agree to float precision for conv and transposed
// conv, with each stride-1 kernel, on shapes that exercise the kernels' tails (widths that are not multiples of
// 16, odd output sizes that leave half Winograd tiles, channel counts that are not multiples of 8).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <tuple>
#include <vector>

#include "common/nn/conv2d.h"
#include "common/nn/kernels/conv3x3_avx512.h"
#include "common/nn/conv_transpose2d.h"
#include "common/nn/kernels/winograd_avx512.h"
#include "common/numpy_random.h"

namespace rcac::nn {
namespace {

struct Pair {
  std::vector<double> d;
  std::vector<float> f;
};
Pair random_pair(size_t n, NumpyRandomState& rng) {
  Pair p{std::vector<double>(n), std::vector<float>(n)};
  for (size_t i = 0; i < n; ++i) p.f[i] = static_cast<float>(rng.randn()), p.d[i] = p.f[i];
  return p;
}
double rel_diff(const std::vector<float>& f, const std::vector<double>& d) {
  double scale = 1e-6, worst = 0;
  for (double v : d) scale = std::max(scale, std::abs(v));
  for (size_t i = 0; i < d.size(); ++i) worst = std::max(worst, std::abs(f[i] - d[i]) / scale);
  return worst;
}

struct ConvCase {
  int batch, in_c, h, w, out_c;
};
// Sets the stride-1 kernel for one test and puts the default back afterwards.
struct KernelScope {
  explicit KernelScope(Conv3x3Kernel k) { set_conv3x3_kernel(k); }
  ~KernelScope() { set_conv3x3_kernel(Conv3x3Kernel::kWinograd); }
};
class DirectConv : public ::testing::TestWithParam<std::tuple<ConvCase, Conv3x3Kernel>> {};

TEST_P(DirectConv, FloatKernelsAgreeWithTheVerifiedDoubleLayers) {
  if (!avx512::available()) GTEST_SKIP() << "no AVX-512 kernels here (this build or this CPU): the float layers use the GEMM path";
  const auto [c, kernel] = GetParam();
  KernelScope scope(kernel);
  const Conv2dShape s{c.batch, c.in_c, c.h, c.w, c.out_c, 1};
  NumpyRandomState rng(21);
  const size_t nx = static_cast<size_t>(c.batch) * c.in_c * c.h * c.w;
  const size_t ny = static_cast<size_t>(c.batch) * c.out_c * s.out_h() * s.out_w();
  auto x = random_pair(nx, rng), w = random_pair(static_cast<size_t>(c.out_c) * c.in_c * 9, rng),
       b = random_pair(c.out_c, rng), g = random_pair(ny, rng);
  Scratch<float> wsf;
  Scratch<double> wsd;
  std::vector<float> yf(ny), dxf(nx), dwf(w.f.size(), 0.f), dbf(c.out_c, 0.f);
  std::vector<double> yd(ny), dxd(nx), dwd(w.d.size(), 0.0), dbd(c.out_c, 0.0);
  conv2d_forward(yf.data(), x.f.data(), w.f.data(), b.f.data(), s, wsf);
  conv2d_forward(yd.data(), x.d.data(), w.d.data(), b.d.data(), s, wsd);
  EXPECT_LT(rel_diff(yf, yd), 1e-5) << "conv forward";
  conv2d_backward(dxf.data(), dwf.data(), dbf.data(), g.f.data(), x.f.data(), w.f.data(), s, wsf);
  conv2d_backward(dxd.data(), dwd.data(), dbd.data(), g.d.data(), x.d.data(), w.d.data(), s, wsd);
  EXPECT_LT(rel_diff(dxf, dxd), 1e-5) << "conv input gradient";
  EXPECT_LT(rel_diff(dwf, dwd), 1e-5) << "conv weight gradient";
  EXPECT_LT(rel_diff(dbf, dbd), 1e-5) << "conv bias gradient";

  // The transposed conv mapping the conv's output shape back to its input shape.
  const ConvTranspose2dShape t{c.batch, c.out_c, s.out_h(), s.out_w(), c.in_c, 1, 0};
  auto wt = random_pair(static_cast<size_t>(c.out_c) * c.in_c * 9, rng), bt = random_pair(c.in_c, rng);
  auto gt = random_pair(nx, rng);
  std::vector<float> of(nx), dinf(ny), dwtf(wt.f.size(), 0.f), dbtf(c.in_c, 0.f);
  std::vector<double> od(nx), dind(ny), dwtd(wt.d.size(), 0.0), dbtd(c.in_c, 0.0);
  conv_transpose2d_forward(of.data(), g.f.data(), wt.f.data(), bt.f.data(), t, wsf);
  conv_transpose2d_forward(od.data(), g.d.data(), wt.d.data(), bt.d.data(), t, wsd);
  EXPECT_LT(rel_diff(of, od), 1e-5) << "deconv forward";
  conv_transpose2d_backward(dinf.data(), dwtf.data(), dbtf.data(), gt.f.data(), g.f.data(), wt.f.data(), t, wsf);
  conv_transpose2d_backward(dind.data(), dwtd.data(), dbtd.data(), gt.d.data(), g.d.data(), wt.d.data(), t, wsd);
  EXPECT_LT(rel_diff(dinf, dind), 1e-5) << "deconv input gradient";
  EXPECT_LT(rel_diff(dwtf, dwtd), 1e-5) << "deconv weight gradient";
  EXPECT_LT(rel_diff(dbtf, dbtd), 1e-5) << "deconv bias gradient";

  // With the input's ReLU backward fused in (half of the random inputs are negative, so the gate matters).
  Conv2dShape sr = s;
  sr.input_relu = true;
  conv2d_backward(dxf.data(), dwf.data(), dbf.data(), g.f.data(), x.f.data(), w.f.data(), sr, wsf);
  conv2d_backward(dxd.data(), dwd.data(), dbd.data(), g.d.data(), x.d.data(), w.d.data(), sr, wsd);
  EXPECT_LT(rel_diff(dxf, dxd), 1e-5) << "conv input gradient through the input's ReLU";
  size_t zeroed = 0;
  for (size_t i = 0; i < nx; ++i) zeroed += (x.d[i] <= 0 && dxd[i] == 0.0);
  EXPECT_GT(zeroed, nx / 4) << "the gate zeroed too little";
  ConvTranspose2dShape tr = t;
  tr.input_relu = true;
  conv_transpose2d_backward(dinf.data(), dwtf.data(), dbtf.data(), gt.f.data(), g.f.data(), wt.f.data(), tr, wsf);
  conv_transpose2d_backward(dind.data(), dwtd.data(), dbtd.data(), gt.d.data(), g.d.data(), wt.d.data(), tr, wsd);
  EXPECT_LT(rel_diff(dinf, dind), 1e-5) << "deconv input gradient through the input's ReLU";
  // Forward with the output ReLU fused in.
  Conv2dShape sf = s;
  sf.relu = true;
  conv2d_forward(yf.data(), x.f.data(), w.f.data(), b.f.data(), sf, wsf);
  conv2d_forward(yd.data(), x.d.data(), w.d.data(), b.d.data(), sf, wsd);
  EXPECT_LT(rel_diff(yf, yd), 1e-5) << "conv forward with ReLU";
  EXPECT_GE(*std::min_element(yf.begin(), yf.end()), 0.0f);
}

struct Stride2Case {
  int batch, in_c, h, w, out_c;
};
class DirectConvStride2 : public ::testing::TestWithParam<Stride2Case> {};

TEST_P(DirectConvStride2, PhasePlaneKernelsAgreeWithTheVerifiedDoubleLayer) {
  if (!avx512::available()) GTEST_SKIP() << "no AVX-512 kernels here (this build or this CPU)";
  const auto c = GetParam();
  const Conv2dShape s{c.batch, c.in_c, c.h, c.w, c.out_c, 2};
  NumpyRandomState rng(22);
  const size_t nx = static_cast<size_t>(c.batch) * c.in_c * c.h * c.w;
  const size_t ny = static_cast<size_t>(c.batch) * c.out_c * s.out_h() * s.out_w();
  auto x = random_pair(nx, rng), w = random_pair(static_cast<size_t>(c.out_c) * c.in_c * 9, rng),
       b = random_pair(c.out_c, rng), g = random_pair(ny, rng);
  Scratch<float> wsf;
  Scratch<double> wsd;
  std::vector<float> yf(ny), dwf(w.f.size(), 0.f), dbf(c.out_c, 0.f);
  std::vector<double> yd(ny), dwd(w.d.size(), 0.0), dbd(c.out_c, 0.0);
  conv2d_forward(yf.data(), x.f.data(), w.f.data(), b.f.data(), s, wsf);
  conv2d_forward(yd.data(), x.d.data(), w.d.data(), b.d.data(), s, wsd);
  EXPECT_LT(rel_diff(yf, yd), 1e-5) << "stride-2 forward";
  conv2d_backward(static_cast<float*>(nullptr), dwf.data(), dbf.data(), g.f.data(), x.f.data(), w.f.data(), s, wsf);
  conv2d_backward(static_cast<double*>(nullptr), dwd.data(), dbd.data(), g.d.data(), x.d.data(), w.d.data(), s, wsd);
  EXPECT_LT(rel_diff(dwf, dwd), 1e-5) << "stride-2 weight gradient";
  EXPECT_LT(rel_diff(dbf, dbd), 1e-5) << "stride-2 bias gradient";
}

// to_phases (two permutes per 32 floats, masked tails) against the definition: phase (py, px) of channel c holds
// in[c][2y + py][2x + px], 0 where that is past the input — for widths below one vector, across one and two vectors
// with tails, and odd and even heights and widths, over a buffer that held other values.
TEST(Phases, EveryPhasePlaneHoldsItsRowsAndColumnsAndZerosPastTheInput) {
  if (!avx512::available()) GTEST_SKIP() << "no AVX-512 kernels here (this build or this CPU)";
  NumpyRandomState rng(2);
  for (const auto& [H, W] : {std::pair{5, 7}, {6, 16}, {9, 31}, {84, 84}, {11, 33}, {4, 65}}) {
    SCOPED_TRACE(std::to_string(H) + "x" + std::to_string(W));
    const int C = 3, PH = (H + 1) / 2, PW = (W + 1) / 2;
    const std::vector<float> in = random_pair(static_cast<size_t>(C) * H * W, rng).f;
    std::vector<float> phases(avx512::phases_size(C, H, W), -9.f);
    avx512::to_phases(phases.data(), in.data(), C, H, W);
    ASSERT_EQ(phases.size(), static_cast<size_t>(C) * 4 * PH * PW);
    for (int c = 0; c < C; ++c)
      for (int ph = 0; ph < 4; ++ph)
        for (int y = 0; y < PH; ++y)
          for (int x = 0; x < PW; ++x) {
            const int sy = 2 * y + ph / 2, sx = 2 * x + ph % 2;
            const float want = sy < H && sx < W ? in[(static_cast<size_t>(c) * H + sy) * W + sx] : 0.f;
            ASSERT_EQ(phases[((static_cast<size_t>(c) * 4 + ph) * PH + y) * PW + x], want)
                << "channel " << c << " phase " << ph << " at " << y << "," << x;
          }
  }
}

TEST(DirectConvFrozen, FrozenWeightsReuseTheirPackingUntilFrozenAgain) {
  if (!avx512::available()) GTEST_SKIP() << "no AVX-512 kernels here (this build or this CPU)";
  const Conv2dShape s{1, 4, 9, 9, 8, 1};
  NumpyRandomState rng(5);
  auto x = random_pair(4 * 81, rng), w = random_pair(8 * 4 * 9, rng), b = random_pair(8, rng);
  Scratch<float> ws;
  std::vector<float> y1(8 * 49), y2(8 * 49), y3(8 * 49);
  std::vector<double> yd(8 * 49);
  Scratch<double> wsd;
  ws.freeze();
  conv2d_forward(y1.data(), x.f.data(), w.f.data(), b.f.data(), s, ws);
  for (auto& v : w.f) v *= 2.0f;  // weights change without a freeze(): the stale packing is still used
  conv2d_forward(y2.data(), x.f.data(), w.f.data(), b.f.data(), s, ws);
  EXPECT_EQ(y1, y2) << "a frozen layer must not repack by itself";
  ws.freeze();  // the refresh: repack
  conv2d_forward(y3.data(), x.f.data(), w.f.data(), b.f.data(), s, ws);
  for (auto& v : w.d) v *= 2.0;
  conv2d_forward(yd.data(), x.d.data(), w.d.data(), b.d.data(), s, wsd);
  EXPECT_LT(rel_diff(y3, yd), 1e-5);
}

INSTANTIATE_TEST_SUITE_P(Shapes, DirectConvStride2,
                         ::testing::Values(Stride2Case{2, 9, 84, 84, 32},  // SAC-AE's first layer
                                           Stride2Case{3, 5, 15, 17, 12},  // odd sizes, channels not multiples of 8
                                           Stride2Case{1, 9, 64, 64, 32},  // batch 1: threads split channels
                                           Stride2Case{2, 2, 3, 4, 9}));   // smallest input

// The two stride-1 kernels compute the same sums in different orders: on SAC-AE's conv1 shape their outputs agree
// to float precision but not bit for bit — which shows that the switch really changes the kernel, and so that the
// cases above test each of them.
TEST(DirectConv, TheTwoStride1KernelsAreDifferentComputationsOfOneResult) {
  if (!avx512::available()) GTEST_SKIP() << "no AVX-512 kernels here (this build or this CPU)";
  const Conv2dShape s{2, 32, 41, 41, 32, 1};
  NumpyRandomState rng(23);
  auto x = random_pair(2 * 32 * 41 * 41, rng), w = random_pair(32 * 32 * 9, rng), b = random_pair(32, rng);
  const size_t ny = 2 * 32 * 39 * 39;
  std::vector<float> yw(ny), yd(ny);
  Scratch<float> ws;
  {
    KernelScope scope(Conv3x3Kernel::kDirect);
    conv2d_forward(yd.data(), x.f.data(), w.f.data(), b.f.data(), s, ws);
  }
  conv2d_forward(yw.data(), x.f.data(), w.f.data(), b.f.data(), s, ws);  // the default: Winograd
  EXPECT_EQ(conv3x3_kernel(), Conv3x3Kernel::kWinograd);
  size_t differ = 0;
  double worst = 0;
  for (size_t i = 0; i < ny; ++i) differ += yw[i] != yd[i], worst = std::max(worst, double(std::abs(yw[i] - yd[i])));
  EXPECT_GT(differ, ny / 10) << "Winograd and direct gave the same bits: the switch did not change the kernel";
  EXPECT_LT(worst, 1e-4);
}

// A wrong weight transform is what these comparisons exist to catch: with the transformed taps of one of the 16
// positions 1 % off (as a wrong entry of G would make them), the result moves far outside the tests' tolerance.
TEST(DirectConv, AWrongWinogradTransformIsCaught) {
  if (!avx512::available()) GTEST_SKIP() << "no AVX-512 kernels here (this build or this CPU)";
  const int I = 5, O = 8, H = 9, W = 13;
  NumpyRandomState rng(24);
  auto x = random_pair(I * H * W, rng), w = random_pair(O * I * 9, rng);
  std::vector<float> U(avx512::winograd_packed_size(O, I)), temp(avx512::winograd_temp_size(I, H, W, O));
  std::vector<float> good((H - 2) * (W - 2) * O), bad(good.size());
  avx512::pack_winograd(U.data(), w.f.data(), O, I, false);
  avx512::conv3x3_winograd(good.data(), x.f.data(), U.data(), nullptr, I, H, W, O, temp.data());
  // Position (ξ, ν) = (1, 1) is xn = 5; U is [xn][output block (one here)][I][8].
  for (int i = 0; i < I; ++i)
    for (int j = 0; j < 8; ++j) U[(5 * I + i) * 8 + j] *= 1.01f;
  avx512::conv3x3_winograd(bad.data(), x.f.data(), U.data(), nullptr, I, H, W, O, temp.data());
  std::vector<double> ref(good.begin(), good.end());
  EXPECT_LT(rel_diff(good, ref), 1e-7);
  EXPECT_GT(rel_diff(bad, ref), 1e-4) << "a 1 % error in one transformed tap went unseen";
}

INSTANTIATE_TEST_SUITE_P(
    Shapes, DirectConv,
    ::testing::Combine(::testing::Values(ConvCase{2, 32, 41, 41, 32},  // SAC-AE's conv1 at 84×84
                                         ConvCase{2, 32, 39, 39, 32},  // conv2: odd output, half tiles at the edge
                                         ConvCase{3, 5, 9, 13, 8},     // tails in every direction
                                         ConvCase{1, 9, 20, 18, 12},   // batch 1: threads share the image
                                         ConvCase{1, 3, 3, 4, 9},      // batch 1, one tile row: a thread has none
                                         ConvCase{2, 3, 3, 3, 9},      // the smallest image: 1×1 output
                                         ConvCase{2, 4, 40, 37, 17}),  // more than 16 tiles per row, odd width
                       ::testing::Values(Conv3x3Kernel::kWinograd, Conv3x3Kernel::kDirect)),
    [](const auto& info) {
      const ConvCase c = std::get<0>(info.param);
      return std::string(conv3x3_kernel_name(std::get<1>(info.param))) + "_" + std::to_string(c.in_c) + "x" +
             std::to_string(c.h) + "x" + std::to_string(c.w) + "to" + std::to_string(c.out_c) + "_b" +
             std::to_string(c.batch);
    });

}  // namespace
}  // namespace rcac::nn
