// bf16_test.cpp — the bf16 mode of the conv layers (common/nn/bf16.h, conv3x3_bf16.h): rounding to nearest even
// on hand-worked bit patterns (scalar and the kernels' vector conversion), and every bf16 layer — conv stride 1
// and 2, transposed conv stride 1, forward, input gradient and weight gradient — against the double layers
// verified by finite differences in layers_test.cpp: forward error ≤ 1e-2 of the output's RMS at every output
// (1.5e-2 for the Winograd variant, see Errors),
// every gradient's cosine similarity to the double gradient ≥ 0.999. Run with each implementation the CPU has
// (native vdpbf16ps, emulated FMAs) and each stride-1 variant (direct; Winograd F(2×2, 3×3) with its transformed
// operands rounded); implementations must agree with each other to float rounding.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "common/nn/bf16.h"
#include "common/nn/conv2d.h"
#include "common/nn/kernels/conv3x3_avx512.h"
#include "common/nn/kernels/conv3x3_bf16.h"
#include "common/nn/conv_transpose2d.h"
#include "common/numpy_random.h"
#include "common/nn/accuracy.h"

namespace rcac::nn {
namespace {

float from_bits(uint32_t u) {
  float f;
  std::memcpy(&f, &u, sizeof f);
  return f;
}

// Bit patterns worked by hand: bf16 keeps the upper 16 bits of a float; the lower 16 decide the rounding.
TEST(Bf16Round, RoundsToNearestWithTiesToEven) {
  EXPECT_EQ(bf16::round_bits(1.0f), 0x3f80);
  EXPECT_EQ(bf16::round_bits(from_bits(0x3f807fffu)), 0x3f80) << "below half an ulp: down";
  EXPECT_EQ(bf16::round_bits(from_bits(0x3f808001u)), 0x3f81) << "above half an ulp: up (truncation gives 3f80)";
  EXPECT_EQ(bf16::round_bits(from_bits(0x3f808000u)), 0x3f80) << "a tie goes to the even neighbour (down)";
  EXPECT_EQ(bf16::round_bits(from_bits(0x3f818000u)), 0x3f82) << "a tie goes to the even neighbour (up)";
  EXPECT_EQ(bf16::round_bits(from_bits(0xbf81c000u)), 0xbf82) << "negative numbers round by magnitude";
  EXPECT_EQ(bf16::round_bits(from_bits(0x3f7fffffu)), 0x3f80) << "the carry moves into the exponent";
  EXPECT_EQ(bf16::round_bits(from_bits(0x7f7fffffu)), 0x7f80) << "the largest float rounds to +Inf";
  EXPECT_EQ(bf16::round_bits(from_bits(0x7f800000u)), 0x7f80) << "+Inf stays +Inf";
  EXPECT_TRUE(std::isnan(bf16::round(std::nanf(""))));
  EXPECT_TRUE(std::isnan(bf16::round(from_bits(0x7f800001u)))) << "a NaN whose payload is all low bits stays NaN";
  EXPECT_EQ(bf16::round(0.0f), 0.0f);
  EXPECT_EQ(bf16::widen(0x4049), 3.140625f);
}

// The kernels' vector conversion (to_pairs) gives the scalar rounding's bits, channel 2c in the low half.
TEST(Bf16Round, TheKernelsConversionMatchesTheScalarRounding) {
  if (!avx512::available()) GTEST_SKIP() << "no AVX-512 kernels here (this build or this CPU)";
  const int C = 3;
  const size_t plane = 37;  // not a multiple of 16: the masked tail
  NumpyRandomState rng(3);
  std::vector<float> src(C * plane);
  for (auto& v : src) v = static_cast<float>(rng.randn());
  src[5] = from_bits(0x3f818000u), src[6] = from_bits(0x3f808001u), src[7] = std::nanf("");
  std::vector<float> pairs(bf16::pairs_size(C, plane));
  bf16::to_pairs(pairs.data(), src.data(), C, plane, plane);
  for (int c2 = 0; c2 < 2; ++c2)
    for (size_t p = 0; p < plane; ++p) {
      uint32_t word;
      std::memcpy(&word, &pairs[c2 * plane + p], sizeof word);
      const uint16_t lo = word & 0xffffu, hi = word >> 16;
      const float a = src[2 * c2 * plane + p];
      if (std::isnan(a))
        EXPECT_TRUE(std::isnan(bf16::widen(lo)));
      else
        EXPECT_EQ(lo, bf16::round_bits(a)) << "channel " << 2 * c2 << " position " << p;
      EXPECT_EQ(hi, 2 * c2 + 1 < C ? bf16::round_bits(src[(2 * c2 + 1) * plane + p]) : 0) << "position " << p;
    }
}

// to_pairs and pad2_pairs under every implementation the CPU has (each picks its own conversions) give the scalar
// rounding's bits: channel 2c in the low half, 2c+1 (or 0) in the high half; pad2_pairs writes zeros on its border of
// 2 over a buffer that held NaNs (it zeroes only the border, so a layer's scratch reused at another size must not
// keep a value there), for odd and even sizes and widths across one vector.
TEST(Bf16Round, EveryImplementationsLayoutsGiveTheScalarRoundingsBits) {
  if (!avx512::available()) GTEST_SKIP() << "no AVX-512 kernels here (this build or this CPU)";
  std::vector<bf16::Impl> which{bf16::Impl::kEmulated};
  if (bf16::missing_isa().empty()) which.push_back(bf16::Impl::kNative);
  const uint32_t nan_bits = 0x7fc00001u;
  for (const bf16::Impl impl : which) {
    SCOPED_TRACE(bf16::impl_name(impl));
    const bf16::Impl saved = bf16::impl();
    bf16::set_impl(impl);
    for (const auto& [H, W] : {std::pair{5, 7}, {6, 16}, {3, 33}}) {
      SCOPED_TRACE(std::to_string(H) + "x" + std::to_string(W));
      const int C = 3, PH = H + 4, PW = W + 4;
      NumpyRandomState rng(7);
      std::vector<float> src(static_cast<size_t>(C) * H * W);
      for (auto& v : src) v = static_cast<float>(rng.randn());
      auto expect = [&](uint32_t word, int c2, int y, int x) {  // the pair of src at (y, x), or 0 outside
        uint32_t want = 0;
        if (y >= 0 && y < H && x >= 0 && x < W) {
          want = bf16::round_bits(src[(static_cast<size_t>(2 * c2) * H + y) * W + x]);
          if (2 * c2 + 1 < C)
            want |= uint32_t{bf16::round_bits(src[(static_cast<size_t>(2 * c2 + 1) * H + y) * W + x])} << 16;
        }
        return word == want;
      };
      std::vector<uint32_t> flat(bf16::pairs_size(C, static_cast<size_t>(H) * W), nan_bits);
      bf16::to_pairs(reinterpret_cast<float*>(flat.data()), src.data(), C, static_cast<size_t>(H) * W,
                     static_cast<size_t>(H) * W);
      std::vector<uint32_t> padded(bf16::padded_pairs_size(C, H, W), nan_bits);
      bf16::pad2_pairs(reinterpret_cast<float*>(padded.data()), src.data(), C, H, W);
      int bad_flat = 0, bad_padded = 0;
      for (int c2 = 0; c2 < 2; ++c2) {
        for (int y = 0; y < H; ++y)
          for (int x = 0; x < W; ++x) bad_flat += !expect(flat[(static_cast<size_t>(c2) * H + y) * W + x], c2, y, x);
        for (int y = 0; y < PH; ++y)
          for (int x = 0; x < PW; ++x)
            bad_padded += !expect(padded[(static_cast<size_t>(c2) * PH + y) * PW + x], c2, y - 2, x - 2);
      }
      EXPECT_EQ(bad_flat, 0) << "to_pairs";
      EXPECT_EQ(bad_padded, 0) << "pad2_pairs";
    }
    bf16::set_impl(saved);
  }
}

struct Pair {
  std::vector<double> d;
  std::vector<float> f;
};
Pair random_pair(size_t n, NumpyRandomState& rng, bool relu = false) {
  Pair p{std::vector<double>(n), std::vector<float>(n)};
  for (size_t i = 0; i < n; ++i) {
    double v = rng.randn();
    if (relu) v = std::max(v, 0.0);  // activations out of a ReLU, as the trunk's inputs are
    p.f[i] = static_cast<float>(v), p.d[i] = v;
  }
  return p;
}
using accuracy::cosine;
using accuracy::err_over_rms;

struct ImplScope {
  explicit ImplScope(bf16::Impl i) : saved(bf16::impl()) { bf16::set_impl(i); }
  ~ImplScope() { bf16::set_impl(saved); }
  bf16::Impl saved;
};
std::vector<bf16::Impl> impls() {
  std::vector<bf16::Impl> v{bf16::Impl::kEmulated};
  if (bf16::missing_isa().empty()) v.push_back(bf16::Impl::kNative);
  if (bf16::cpu_has_amx()) v.push_back(bf16::Impl::kAmx);
  return v;
}

struct VariantScope {
  explicit VariantScope(bf16::Variant v) : saved(bf16::variant()) { bf16::set_variant(v); }
  ~VariantScope() { bf16::set_variant(saved); }
  bf16::Variant saved;
};
// The stride-1 kernels and the implementations each runs on (the Winograd kernel has no AMX form: it runs on the
// dot products where AMX is chosen, so AMX adds nothing to test there).
struct Kernel {
  bf16::Variant variant;
  bf16::Impl impl;
};
std::vector<Kernel> kernels() {
  std::vector<Kernel> v;
  for (const bf16::Impl i : impls()) v.push_back({bf16::Variant::kDirect, i});
  for (const bf16::Impl i : impls())
    if (i != bf16::Impl::kAmx) v.push_back({bf16::Variant::kWinograd, i});
  return v;
}
std::string kernel_name(const Kernel& k) {
  return std::string(bf16::impl_name(k.impl)) + "/" + bf16::variant_name(k.variant);
}

struct Case {
  const char* name;
  int batch, in_c, h, w, out_c, stride;
};
class Bf16Layer : public ::testing::TestWithParam<Case> {};

// One layer's bf16 results and the double reference, with the bounds of the bf16 mode.
// The Winograd variant rounds the transformed operands — sums of up to four inputs, and weight combinations with
// halves — not x and w: its worst forward error measured 0.0117 of the RMS (sac_ae_conv1's transposed conv; the
// direct kernel's 0.0083 there), so its forward bound is 1.5e-2, the direct kernel's 1e-2. Its gradients meet the
// same cosine bound.
struct Errors {
  double forward_bound = accuracy::kBf16ForwardBound;
  std::vector<std::string> what;
  std::vector<double> value;
  void forward(const std::string& w, const std::vector<float>& f, const std::vector<double>& d) {
    what.push_back(w + " forward err/rms"), value.push_back(err_over_rms(f, d));
    EXPECT_LE(value.back(), forward_bound) << w << " forward";
  }
  void grad(const std::string& w, const std::vector<float>& f, const std::vector<double>& d) {
    what.push_back(w + " cosine"), value.push_back(cosine(f, d));
    EXPECT_GE(value.back(), 0.999) << w;
  }
};

TEST_P(Bf16Layer, EveryBf16PassStaysWithinItsBoundsOfTheDoubleLayer) {
  if (!avx512::available()) GTEST_SKIP() << "no AVX-512 kernels here (this build or this CPU)";
  const Case c = GetParam();
  for (const Kernel& kernel : kernels()) {
    if (c.stride != 1 && kernel.variant != bf16::Variant::kDirect) continue;  // stride 2 has one kernel
    SCOPED_TRACE(kernel_name(kernel));
    ImplScope scope(kernel.impl);
    VariantScope vscope(kernel.variant);
    Conv2dShape s{c.batch, c.in_c, c.h, c.w, c.out_c, c.stride};
    s.bf16 = true;
    Conv2dShape sd = s;
    sd.bf16 = false;
    NumpyRandomState rng(31);
    const size_t nx = static_cast<size_t>(c.batch) * c.in_c * c.h * c.w;
    const size_t ny = static_cast<size_t>(c.batch) * c.out_c * s.out_h() * s.out_w();
    auto x = random_pair(nx, rng, true), w = random_pair(static_cast<size_t>(c.out_c) * c.in_c * 9, rng),
         b = random_pair(c.out_c, rng), g = random_pair(ny, rng);
    for (auto* t : {&w}) {  // weights at the scale of the networks' initialisation (≈ 1/sqrt(fan-in))
      const double k = 1.0 / std::sqrt(9.0 * c.in_c);
      for (size_t i = 0; i < t->d.size(); ++i) t->d[i] *= k, t->f[i] = static_cast<float>(t->d[i]);
    }
    Scratch<float> wsf;
    Scratch<double> wsd;
    Errors e;
    if (kernel.variant == bf16::Variant::kWinograd) e.forward_bound = accuracy::kBf16WinogradForwardBound;
    std::vector<float> yf(ny), dxf(nx), dwf(w.f.size(), 0.f), dbf(c.out_c, 0.f);
    std::vector<double> yd(ny), dxd(nx), dwd(w.d.size(), 0.0), dbd(c.out_c, 0.0);
    conv2d_forward(yf.data(), x.f.data(), w.f.data(), b.f.data(), s, wsf);
    conv2d_forward(yd.data(), x.d.data(), w.d.data(), b.d.data(), sd, wsd);
    e.forward("conv", yf, yd);
    float* dx = c.stride == 1 ? dxf.data() : nullptr;
    conv2d_backward(dx, dwf.data(), dbf.data(), g.f.data(), x.f.data(), w.f.data(), s, wsf);
    conv2d_backward(c.stride == 1 ? dxd.data() : nullptr, dwd.data(), dbd.data(), g.d.data(), x.d.data(), w.d.data(),
                    sd, wsd);
    if (dx) e.grad("conv input gradient", dxf, dxd);
    e.grad("conv weight gradient", dwf, dwd);
    e.grad("conv bias gradient", dbf, dbd);
    if (c.stride == 1) {  // the transposed conv from the conv's output shape back to its input shape
      ConvTranspose2dShape t{c.batch, c.out_c, s.out_h(), s.out_w(), c.in_c, 1, 0};
      t.bf16 = true;
      ConvTranspose2dShape td = t;
      td.bf16 = false;
      auto wt = random_pair(static_cast<size_t>(c.out_c) * c.in_c * 9, rng), bt = random_pair(c.in_c, rng);
      const double k = 1.0 / std::sqrt(9.0 * c.out_c);
      for (size_t i = 0; i < wt.d.size(); ++i) wt.d[i] *= k, wt.f[i] = static_cast<float>(wt.d[i]);
      auto gt = random_pair(nx, rng);
      auto gin = random_pair(ny, rng, true);
      std::vector<float> of(nx), dinf(ny), dwtf(wt.f.size(), 0.f), dbtf(c.in_c, 0.f);
      std::vector<double> od(nx), dind(ny), dwtd(wt.d.size(), 0.0), dbtd(c.in_c, 0.0);
      conv_transpose2d_forward(of.data(), gin.f.data(), wt.f.data(), bt.f.data(), t, wsf);
      conv_transpose2d_forward(od.data(), gin.d.data(), wt.d.data(), bt.d.data(), td, wsd);
      e.forward("deconv", of, od);
      conv_transpose2d_backward(dinf.data(), dwtf.data(), dbtf.data(), gt.f.data(), gin.f.data(), wt.f.data(), t, wsf);
      conv_transpose2d_backward(dind.data(), dwtd.data(), dbtd.data(), gt.d.data(), gin.d.data(), wt.d.data(), td,
                                wsd);
      e.grad("deconv input gradient", dinf, dind);
      e.grad("deconv weight gradient", dwtf, dwtd);
      // The fused ReLU gate of the input gradient works in bf16 as in fp32.
      Conv2dShape sr = s, srd = sd;
      sr.input_relu = srd.input_relu = true;
      conv2d_backward(dxf.data(), dwf.data(), dbf.data(), g.f.data(), x.f.data(), w.f.data(), sr, wsf);
      conv2d_backward(dxd.data(), dwd.data(), dbd.data(), g.d.data(), x.d.data(), w.d.data(), srd, wsd);
      e.grad("conv input gradient through the input's ReLU", dxf, dxd);
    }
    for (size_t i = 0; i < e.what.size(); ++i) RecordProperty(e.what[i], std::to_string(e.value[i]));
    std::string line;
    for (size_t i = 0; i < e.what.size(); ++i) line += e.what[i] + " " + std::to_string(e.value[i]) + "; ";
    std::printf("[%s, %s] %s\n", c.name, kernel_name(kernel).c_str(), line.c_str());
  }
}

INSTANTIATE_TEST_SUITE_P(Shapes, Bf16Layer,
                         ::testing::Values(Case{"sac_ae_conv1", 2, 32, 41, 41, 32, 1},
                                           Case{"odd_tails", 3, 5, 15, 17, 12, 1},  // odd channels, masked tails
                                           Case{"wide", 1, 40, 12, 13, 36, 1},      // more than 32 channels: K-chunks
                                           Case{"sac_ae_conv0", 2, 9, 84, 84, 32, 2},
                                           Case{"odd_stride2", 2, 3, 15, 17, 9, 2}),
                         [](const auto& info) { return std::string(info.param.name); });

// The implementations multiply the same rounded operands: native and emulated in the same order — so with the same
// bits, every layout's rounding included (native: the conversion instructions) — AMX in its own (tile) order, so
// all agree to float rounding of the sums. Stride 1 and the stride-2 first layer (its input gradient is not
// computed: the learner never asks for it).
TEST(Bf16Impl, EveryImplementationComputesTheSameProducts) {
  if (!bf16::missing_isa().empty()) GTEST_SKIP() << "no native bf16 here: " << bf16::missing_isa();
  for (const Conv2dShape shape : {Conv2dShape{2, 32, 23, 23, 32, 1}, Conv2dShape{2, 9, 24, 23, 32, 2}}) {
    Conv2dShape s = shape;
    s.bf16 = true;
    SCOPED_TRACE("stride " + std::to_string(s.stride));
    const bool with_dx = s.stride == 1;
    NumpyRandomState rng(9);
    const size_t nx = static_cast<size_t>(s.batch) * s.in_c * s.in_h * s.in_w,
                 ny = static_cast<size_t>(s.batch) * s.out_c * s.out_h() * s.out_w();
    auto x = random_pair(nx, rng), w = random_pair(static_cast<size_t>(s.out_c) * s.in_c * 9, rng),
         b = random_pair(s.out_c, rng), g = random_pair(ny, rng);
    Scratch<float> ws;
    std::vector<std::vector<float>> y(3), dx(3), dw(3), db(3);
    const std::vector<bf16::Impl> which = impls();
    for (size_t k = 0; k < which.size(); ++k) {
      ImplScope scope(which[k]);
      y[k].resize(ny), dx[k].assign(nx, 0.f), dw[k].assign(w.f.size(), 0.f), db[k].assign(s.out_c, 0.f);
      conv2d_forward(y[k].data(), x.f.data(), w.f.data(), b.f.data(), s, ws);
      conv2d_backward(with_dx ? dx[k].data() : nullptr, dw[k].data(), db[k].data(), g.f.data(), x.f.data(),
                      w.f.data(), s, ws);
    }
    auto worst = [](const std::vector<float>& a, const std::vector<float>& c) {
      double m = 0, scale = 1e-30;
      for (size_t i = 0; i < a.size(); ++i)
        m = std::max(m, double(std::abs(a[i] - c[i]))), scale = std::max(scale, double(std::abs(c[i])));
      return m / scale;
    };
    for (size_t k = 1; k < which.size(); ++k) {
      SCOPED_TRACE(bf16::impl_name(which[k]));
      EXPECT_LT(worst(y[k], y[0]), 1e-5);
      if (with_dx) {
        EXPECT_LT(worst(dx[k], dx[0]), 1e-5);
      }
      EXPECT_LT(worst(dw[k], dw[0]), 1e-5);
      if (which[k] == bf16::Impl::kNative) {
        EXPECT_EQ(y[k], y[0]) << "forward";
        if (with_dx) {
          EXPECT_EQ(dx[k], dx[0]) << "input gradient";
        }
        EXPECT_EQ(dw[k], dw[0]) << "weight gradient";
      }
    }
    if (which.back() == bf16::Impl::kAmx && s.stride == 1) {  // summed in another order: the switch really changed
      EXPECT_NE(y[0], y[which.size() - 1]) << "forward";    // the kernels
      EXPECT_NE(dx[0], dx[which.size() - 1]) << "input gradient";
      EXPECT_NE(dw[0], dw[which.size() - 1]) << "weight gradient";
    }
  }
}

// The Winograd variant: native and emulated products agree to float rounding (they multiply the same rounded
// transformed operands in the same order); its results are not the direct kernel's (it rounds other operands, so
// the switch really changed the kernel, in every stride-1 pass); and with frozen weights (inference, where each
// layer's packed weights are cached) switching the variant packs the weights for the kernel that runs.
TEST(Bf16Winograd, RunsItsOwnKernelOnEveryImplementationAndPacking) {
  if (!avx512::available()) GTEST_SKIP() << "no AVX-512 kernels here (this build or this CPU)";
  Conv2dShape s{2, 32, 23, 23, 32, 1};
  s.bf16 = true;
  NumpyRandomState rng(9);
  const size_t nx = 2 * 32 * 23 * 23, ny = 2 * 32 * 21 * 21;
  auto x = random_pair(nx, rng), w = random_pair(32 * 32 * 9, rng), b = random_pair(32, rng), g = random_pair(ny, rng);
  struct Out {
    std::vector<float> y, dx;
  };
  auto run = [&](bf16::Variant v, bf16::Impl i, Scratch<float>& ws) {
    ImplScope scope(i);
    VariantScope vscope(v);
    Out o{std::vector<float>(ny), std::vector<float>(nx)};
    std::vector<float> dw(w.f.size(), 0.f), db(32, 0.f);
    conv2d_forward(o.y.data(), x.f.data(), w.f.data(), b.f.data(), s, ws);
    conv2d_backward(o.dx.data(), dw.data(), db.data(), g.f.data(), x.f.data(), w.f.data(), s, ws);
    return o;
  };
  auto worst = [](const std::vector<float>& a, const std::vector<float>& c) {
    double m = 0, scale = 1e-30;
    for (size_t i = 0; i < a.size(); ++i)
      m = std::max(m, double(std::abs(a[i] - c[i]))), scale = std::max(scale, double(std::abs(c[i])));
    return m / scale;
  };
  Scratch<float> ws;
  const Out wino = run(bf16::Variant::kWinograd, bf16::Impl::kEmulated, ws);
  const Out direct = run(bf16::Variant::kDirect, bf16::Impl::kEmulated, ws);
  EXPECT_NE(wino.y, direct.y) << "forward";
  EXPECT_NE(wino.dx, direct.dx) << "input gradient";
  EXPECT_LT(worst(wino.y, direct.y), 2e-2) << "both are the same layer to bf16 accuracy";
  const bf16::Impl fast = bf16::missing_isa().empty() ? bf16::Impl::kNative : bf16::Impl::kEmulated;
  if (fast == bf16::Impl::kNative) {
    const Out native = run(bf16::Variant::kWinograd, bf16::Impl::kNative, ws);
    EXPECT_LT(worst(native.y, wino.y), 1e-5);
    EXPECT_LT(worst(native.dx, wino.dx), 1e-5);
  }
  Scratch<float> frozen;
  frozen.freeze();
  const Out frozen_direct = run(bf16::Variant::kDirect, fast, frozen);
  const Out frozen_wino = run(bf16::Variant::kWinograd, fast, frozen);
  const Out fresh_wino = run(bf16::Variant::kWinograd, fast, ws);
  EXPECT_EQ(frozen_wino.y, fresh_wino.y) << "the Winograd kernel read weights packed for the direct one";
  EXPECT_NE(frozen_direct.y, frozen_wino.y);
}

// x with every value rounded to bf16 (both copies), and the check that a bf16 pass `f` is the double layer on its
// rounded operands (`on_rounded`, to float summation error) and not the one on the unrounded ones.
Pair rounded(Pair p) {
  for (size_t i = 0; i < p.f.size(); ++i) p.f[i] = bf16::round(p.f[i]), p.d[i] = p.f[i];
  return p;
}
void expect_rounded_operands(const char* pass, const std::vector<float>& f, const std::vector<double>& on_rounded,
                             const std::vector<double>& on_unrounded) {
  EXPECT_LT(err_over_rms(f, on_rounded), 1e-5) << pass;
  EXPECT_GT(err_over_rms(f, on_unrounded), 1e-4) << pass << ": the operands were not rounded";
}

// The bf16 mode really rounds its operands: every pass of a bf16 layer matches the double layer run on the
// bf16-rounded operands of that pass (forward: x and w; input gradient: dY and w; weight gradient: dY and x) to
// float summation error, and is far from the double layer on the unrounded operands — which an fp32 fallback would
// match instead (its error against the rounded reference is the bf16 rounding, ≈ 1e-3, not ≈ 1e-6).
TEST(Bf16Impl, EveryPassRoundsItsOperandsToBf16) {
  if (!avx512::available()) GTEST_SKIP() << "no AVX-512 kernels here (this build or this CPU)";
  for (const bf16::Impl impl : impls()) {
    SCOPED_TRACE(bf16::impl_name(impl));
    for (const int stride : {1, 2}) {
      SCOPED_TRACE("stride " + std::to_string(stride));
      ImplScope scope(impl);
      Conv2dShape s{2, 6, 15, 17, 10, stride};
      s.bf16 = true;
      Conv2dShape sd = s;
      sd.bf16 = false;
      NumpyRandomState rng(5);
      const size_t nx = 2 * 6 * 15 * 17, ny = 2 * 10 * static_cast<size_t>(s.out_h()) * s.out_w();
      const Pair x = random_pair(nx, rng), w = random_pair(10 * 6 * 9, rng), b = random_pair(10, rng),
                 g = random_pair(ny, rng);
      const Pair xr = rounded(x), wr = rounded(w), gr = rounded(g);
      Scratch<float> wsf;
      Scratch<double> wsd;
      std::vector<float> y(ny), dx(nx), dw(w.f.size(), 0.f), db(10, 0.f);
      conv2d_forward(y.data(), x.f.data(), w.f.data(), b.f.data(), s, wsf);
      conv2d_backward(stride == 1 ? dx.data() : nullptr, dw.data(), db.data(), g.f.data(), x.f.data(), w.f.data(), s,
                      wsf);
      // The references: double layers on the rounded operands of each pass, and on the unrounded ones.
      std::vector<double> y_r(ny), y_u(ny), dx_r(nx), dx_u(nx), dw_r(w.d.size(), 0.0), dw_u(w.d.size(), 0.0),
          db_r(10, 0.0), scratch_dw(w.d.size(), 0.0), scratch_db(10, 0.0);
      conv2d_forward(y_r.data(), xr.d.data(), wr.d.data(), b.d.data(), sd, wsd);
      conv2d_forward(y_u.data(), x.d.data(), w.d.data(), b.d.data(), sd, wsd);
      if (stride == 1) {  // the input gradient reads dY and w
        conv2d_backward(dx_r.data(), scratch_dw.data(), scratch_db.data(), gr.d.data(), x.d.data(), wr.d.data(), sd,
                        wsd);
        conv2d_backward(dx_u.data(), scratch_dw.data(), scratch_db.data(), g.d.data(), x.d.data(), w.d.data(), sd, wsd);
      }
      // the weight gradient reads dY and x
      conv2d_backward(static_cast<double*>(nullptr), dw_r.data(), db_r.data(), gr.d.data(), xr.d.data(), w.d.data(), sd,
                      wsd);
      conv2d_backward(static_cast<double*>(nullptr), dw_u.data(), scratch_db.data(), g.d.data(), x.d.data(), w.d.data(),
                      sd, wsd);
      expect_rounded_operands("forward", y, y_r, y_u);
      expect_rounded_operands("weight gradient", dw, dw_r, dw_u);
      if (stride == 1) expect_rounded_operands("input gradient", dx, dx_r, dx_u);
    }
  }
}

// The same for the transposed conv, stride 1 (direct kernels) and stride 2 with output padding (the decoder's last
// layer, on the bf16 GEMM): forward reads x and w, the input gradient dY and w, the weight gradient x and dY — each
// pass against the double layer on its own rounded operands, and away from the unrounded ones.
TEST(Bf16Impl, EveryTransposedPassRoundsItsOperandsToBf16) {
  if (!avx512::available()) GTEST_SKIP() << "no AVX-512 kernels here (this build or this CPU)";
  for (const bf16::Impl impl : impls()) {
    SCOPED_TRACE(bf16::impl_name(impl));
    ImplScope scope(impl);
    for (const int stride : {1, 2}) {
    SCOPED_TRACE("stride " + std::to_string(stride));
    ConvTranspose2dShape t{2, 6, 13, 15, 10, stride, stride - 1};
    t.bf16 = true;
    ConvTranspose2dShape td = t;
    td.bf16 = false;
    NumpyRandomState rng(8);
    const size_t nx = 2 * 6 * 13 * 15, ny = 2 * 10 * static_cast<size_t>(t.out_h()) * t.out_w();
    const Pair x = random_pair(nx, rng), w = random_pair(6 * 10 * 9, rng), b = random_pair(10, rng),
               g = random_pair(ny, rng);
    const Pair xr = rounded(x), wr = rounded(w), gr = rounded(g);
    Scratch<float> wsf;
    Scratch<double> wsd;
    std::vector<float> y(ny), dx(nx), dw(w.f.size(), 0.f), db(10, 0.f);
    conv_transpose2d_forward(y.data(), x.f.data(), w.f.data(), b.f.data(), t, wsf);
    conv_transpose2d_backward(dx.data(), dw.data(), db.data(), g.f.data(), x.f.data(), w.f.data(), t, wsf);
    std::vector<double> y_r(ny), y_u(ny), dx_r(nx), dx_u(nx), dw_r(w.d.size(), 0.0), dw_u(w.d.size(), 0.0),
        db_s(10, 0.0), dw_s(w.d.size(), 0.0), dx_s(nx);  // *_s: the outputs a call needs but this test does not
    conv_transpose2d_forward(y_r.data(), xr.d.data(), wr.d.data(), b.d.data(), td, wsd);
    conv_transpose2d_forward(y_u.data(), x.d.data(), w.d.data(), b.d.data(), td, wsd);
    conv_transpose2d_backward(dx_r.data(), dw_s.data(), db_s.data(), gr.d.data(), x.d.data(), wr.d.data(), td, wsd);
    conv_transpose2d_backward(dx_u.data(), dw_s.data(), db_s.data(), g.d.data(), x.d.data(), w.d.data(), td, wsd);
    conv_transpose2d_backward(dx_s.data(), dw_r.data(), db_s.data(), gr.d.data(), xr.d.data(), w.d.data(), td, wsd);
    conv_transpose2d_backward(dx_s.data(), dw_u.data(), db_s.data(), g.d.data(), x.d.data(), w.d.data(), td, wsd);
    expect_rounded_operands("forward", y, y_r, y_u);
    expect_rounded_operands("weight gradient", dw, dw_r, dw_u);
    expect_rounded_operands("input gradient", dx, dx_r, dx_u);
    }
  }
}

// Switching the implementation switches the kernels that run (native and emulated give the same bits, so only the
// calls show it): for each implementation this CPU has, a bf16 layer's passes are counted under it and no other.
TEST(Bf16Impl, TheImplementationAskedForIsTheOneThatRuns) {
  if (!avx512::available()) GTEST_SKIP() << "no AVX-512 kernels here (this build or this CPU)";
  Conv2dShape s{1, 4, 9, 9, 4, 1};
  s.bf16 = true;
  NumpyRandomState rng(3);
  const Pair x = random_pair(4 * 81, rng), w = random_pair(4 * 4 * 9, rng), b = random_pair(4, rng),
             g = random_pair(4 * 49, rng);
  Scratch<float> ws;
  std::vector<float> y(4 * 49), dx(4 * 81), dw(w.f.size(), 0.f), db(4, 0.f);
  const std::vector<bf16::Impl> all{bf16::Impl::kAmx, bf16::Impl::kNative, bf16::Impl::kEmulated};
  for (const bf16::Impl impl : impls()) {
    SCOPED_TRACE(bf16::impl_name(impl));
    ImplScope scope(impl);
    std::vector<uint64_t> before;
    for (const bf16::Impl i : all) before.push_back(bf16::kernel_calls(i));
    conv2d_forward(y.data(), x.f.data(), w.f.data(), b.f.data(), s, ws);
    conv2d_backward(dx.data(), dw.data(), db.data(), g.f.data(), x.f.data(), w.f.data(), s, ws);
    for (size_t k = 0; k < all.size(); ++k) {
      const uint64_t calls = bf16::kernel_calls(all[k]) - before[k];
      if (all[k] == impl)
        EXPECT_GE(calls, 3u) << bf16::impl_name(all[k]);  // forward, input gradient, weight gradient
      else
        EXPECT_EQ(calls, 0u) << bf16::impl_name(all[k]);
    }
  }
  EXPECT_GE(impls().size(), bf16::missing_isa().empty() ? 2u : 1u);  // native bf16 here: both switch positions ran
}

TEST(Bf16Impl, TheNativeImplementationIsRefusedWhereTheCpuLacksIt) {
  if (bf16::missing_isa().empty()) {
    EXPECT_EQ(bf16::impl(), bf16::cpu_has_amx() ? bf16::Impl::kAmx : bf16::Impl::kNative)
        << "the fastest implementation is the default";
    EXPECT_TRUE(bf16::cpu_has_native());
  } else {
    EXPECT_THROW(bf16::set_impl(bf16::Impl::kNative), std::runtime_error);
    EXPECT_EQ(bf16::impl(), bf16::Impl::kEmulated);
  }
}

}  // namespace
}  // namespace rcac::nn
