// bench_winograd_error.cpp — the table of `rcac-bench winograd-error` (bench_winograd_error.h): random layers drawn
// as kernels/bf16_test.cpp draws them (2 samples, 32 → 32 channels, 41×41, ReLU'd normal inputs, weights at
// 1/√fan-in, a normal bias in the output whose RMS the error is divided by), as a conv and as the transposed conv's
// zero-padded correlation, the worst error over the seeds. Never times anything.
#include "tools/bench/bench_winograd_error.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "common/nn/accuracy.h"
#include "common/numpy_random.h"
#include "tools/bench/winograd_tiles.h"

namespace rcac::bench {

namespace {
constexpr int kChannels = 32, kSide = 41, kSamples = 2;

struct Layer {  // one random layer in double and its float copy; x holds kSamples inputs of I × H × W
  int I = 0, H = 0, W = 0, O = 0;
  std::vector<double> xd, wd, bd;
  std::vector<float> xf, wf;
};
// pad 0: the conv's input (kSide²); pad 2: the transposed conv's input ((kSide − 2)²) zero-padded by 2.
Layer random_layer(uint32_t seed, int pad) {
  NumpyRandomState rng(seed);
  Layer l;
  l.I = l.O = kChannels;
  const int inner = pad ? kSide - 2 : kSide;
  l.H = l.W = inner + 2 * pad;
  const size_t plane = static_cast<size_t>(l.H) * l.W;
  l.xd.assign(kSamples * l.I * plane, 0.0);
  for (int c = 0; c < kSamples * l.I; ++c)
    for (int y = 0; y < inner; ++y)
      for (int x = 0; x < inner; ++x) l.xd[c * plane + (y + pad) * l.W + x + pad] = std::max(rng.randn(), 0.0);
  l.wd.resize(static_cast<size_t>(l.O) * l.I * 9);
  const double k = 1.0 / std::sqrt(9.0 * l.I);
  for (double& v : l.wd) v = rng.randn() * k;
  l.bd.resize(l.O);
  for (double& v : l.bd) v = rng.randn();
  l.xf.assign(l.xd.begin(), l.xd.end());
  l.wf.assign(l.wd.begin(), l.wd.end());
  return l;
}

// The layer's output over its samples, bias added: `correlate(x of sample n)` for each n.
template <class T, class F>
std::vector<T> layer_output(const Layer& l, F&& correlate) {
  std::vector<T> out;
  const size_t in_sz = static_cast<size_t>(l.I) * l.H * l.W, plane = static_cast<size_t>(l.H - 2) * (l.W - 2);
  for (int n = 0; n < kSamples; ++n) {
    std::vector<T> y = correlate(n * in_sz);
    for (int o = 0; o < l.O; ++o)
      for (size_t p = 0; p < plane; ++p) y[o * plane + p] += static_cast<T>(l.bd[o]);
    out.insert(out.end(), y.begin(), y.end());
  }
  return out;
}

struct Row {
  int m = 0;  // 0: direct
  Rounding rounding = Rounding::kBf16;
  double products = 9;     // multiplies per output and input channel (bf16 ones, but for the fp32 rows)
  double err[2] = {0, 0};  // worst err/RMS: conv, transposed conv
  std::string name() const {
    if (m == 0) return "direct, x and w in bf16";
    return "F(" + std::to_string(m) + "x" + std::to_string(m) + ",3x3), " + rounding_name(rounding);
  }
};
}  // namespace

void add_winograd_error_command(CLI::App& app) {
  struct Options {
    int seeds = 3;
    bool json = false;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("winograd-error",
                                 "forward error of bf16 products in the Winograd domain for tiles F(2x2), F(3x3), "
                                 "F(4x4), F(6x6), F(8x8), rounded once or split, beside the direct bf16 kernel's "
                                 "(scalar models against a double reference)");
  cmd->add_option("--seeds", o->seeds, "random layers per case (the worst is reported)")->check(CLI::Range(1, 100));
  cmd->add_flag("--json", o->json, "print one JSON object");
  cmd->callback([o] {
    std::vector<Row> rows{{0, Rounding::kBf16, 9}};
    for (const int m : {2, 3, 4, 6, 8}) {
      const double per_product = static_cast<double>(m + 2) * (m + 2) / (m * m);
      for (const Rounding r :
           {Rounding::kNone, Rounding::kBf16, Rounding::kSplitU, Rounding::kSplitV, Rounding::kSplitUV})
        rows.push_back({m, r, per_product * std::max(1, bf16_products(r))});
    }
    for (int s = 0; s < o->seeds; ++s)
      for (int c = 0; c < 2; ++c) {
        const Layer l = random_layer(static_cast<uint32_t>(1000 + 2 * s + c), c == 0 ? 0 : 2);
        const auto ref = layer_output<double>(l, [&](size_t at) {
          return direct_correlate(l.xd.data() + at, l.wd.data(), l.I, l.H, l.W, l.O, false);
        });
        for (Row& r : rows) {
          const auto y = layer_output<float>(l, [&](size_t at) {
            return r.m == 0 ? direct_correlate(l.xf.data() + at, l.wf.data(), l.I, l.H, l.W, l.O, true)
                            : winograd_correlate(l.xf.data() + at, l.wf.data(), l.I, l.H, l.W, l.O, r.m, r.rounding);
          });
          r.err[c] = std::max(r.err[c], nn::accuracy::err_over_rms(y, ref));
        }
      }
    using nn::accuracy::kBf16ForwardBound;
    using nn::accuracy::kBf16WinogradForwardBound;
    const double direct = std::max(rows.front().err[0], rows.front().err[1]);
    if (o->json) {
      nlohmann::json j{{"seeds", o->seeds},
                       {"samples", kSamples},
                       {"channels", kChannels},
                       {"side", kSide},
                       {"direct_bound", kBf16ForwardBound},
                       {"winograd_variant_bound", kBf16WinogradForwardBound},
                       {"rows", nlohmann::json::array()}};
      for (const Row& r : rows)
        j["rows"].push_back({{"kernel", r.name()},
                             {"tile", r.m},
                             {"rounding", r.m ? rounding_name(r.rounding) : "x, w in bf16"},
                             {"products_per_output", r.products},
                             {"conv_err_over_rms", r.err[0]},
                             {"deconv_err_over_rms", r.err[1]},
                             {"over_direct", std::max(r.err[0], r.err[1]) / direct}});
      std::cout << j.dump(2) << "\n";
      return;
    }
    std::printf("rcac-bench winograd-error — worst forward error / RMS over %d random layers (%d samples, %d→%d "
                "channels, %dx%d; scalar models, fp32 transforms and sums)\n%-34s %9s %10s %10s %9s  %s\n",
                o->seeds, kSamples, kChannels, kChannels, kSide, kSide, "kernel", "products", "conv", "deconv",
                "x direct", "bounds");
    for (const Row& r : rows) {
      const double worst = std::max(r.err[0], r.err[1]);
      const char* verdict = worst <= kBf16ForwardBound           ? "meets 1e-2"
                            : worst <= kBf16WinogradForwardBound ? "meets 1.5e-2 only"
                                                                 : "fails both";
      std::printf("%-34s %9.2f %10.3g %10.3g %9.3g  %s\n", r.name().c_str(), r.products, r.err[0], r.err[1],
                  worst / direct, verdict);
    }
    std::printf("products: multiplies per output and input channel (direct 9; fp32 ones on the fp32 rows, bf16 ones "
                "on the others). Bounds: the forward bounds of the bf16 kernels' tests (direct %.0e, the bf16 "
                "Winograd variant %.1e).\n",
                kBf16ForwardBound, kBf16WinogradForwardBound);
  });
}

}  // namespace rcac::bench
