// bench_winograd_error.cpp — the table of `rcac-bench winograd-error` (bench_winograd_error.h): random layers of
// the bf16 layer test's shape (32 → 32 channels, 41×41, ReLU'd normal inputs, weights at 1/√fan-in), as a conv
// and as the transposed conv's zero-padded correlation, the worst error over the seeds. Never times anything.
#include "tools/bench/bench_winograd_error.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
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
constexpr int kChannels = 32, kSide = 41;

struct Layer {  // one random layer, in double and its float copy
  int I = 0, H = 0, W = 0, O = 0;
  std::vector<double> xd, wd;
  std::vector<float> xf, wf;
};
// pad 0: the conv's input (kSide²); pad 2: the transposed conv's input (kSide − 2)², zero-padded by 2.
Layer random_layer(uint32_t seed, int pad) {
  NumpyRandomState rng(seed);
  Layer l;
  l.I = l.O = kChannels;
  const int inner = pad ? kSide - 2 : kSide;
  l.H = l.W = inner + 2 * pad;
  l.xd.assign(static_cast<size_t>(l.I) * l.H * l.W, 0.0);
  for (int c = 0; c < l.I; ++c)
    for (int y = 0; y < inner; ++y)
      for (int x = 0; x < inner; ++x)
        l.xd[(static_cast<size_t>(c) * l.H + y + pad) * l.W + x + pad] = std::max(rng.randn(), 0.0);
  l.wd.resize(static_cast<size_t>(l.O) * l.I * 9);
  const double k = 1.0 / std::sqrt(9.0 * l.I);
  for (double& v : l.wd) v = rng.randn() * k;
  l.xf.assign(l.xd.begin(), l.xd.end());
  l.wf.assign(l.wd.begin(), l.wd.end());
  return l;
}

struct Row {
  std::string name;
  int m = 0;              // 0: direct
  bool bf16 = false;
  double products = 9;    // multiplies per output and input channel
  double err[2] = {0, 0};  // worst err/RMS: conv, transposed conv
};
}  // namespace

void add_winograd_error_command(CLI::App& app) {
  struct Options {
    int seeds = 3;
    bool json = false;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("winograd-error",
                                 "forward error of bf16 products in the Winograd domain for every tile size, beside "
                                 "the direct bf16 kernel's (scalar models against a double reference)");
  cmd->add_option("--seeds", o->seeds, "random layers per case (the worst is reported)")->check(CLI::Range(1, 100));
  cmd->add_flag("--json", o->json, "print one JSON object");
  cmd->callback([o] {
    std::vector<Row> rows{{"direct, x and w in bf16", 0, true, 9}};
    for (const int m : {2, 4, 6}) {
      const double a = m + 2, products = a * a / (m * m);
      const std::string tile = "F(" + std::to_string(m) + "x" + std::to_string(m) + ",3x3)";
      rows.push_back({tile + ", U and V in bf16", m, true, products});
      rows.push_back({tile + ", fp32 (for scale)", m, false, products});
    }
    for (int s = 0; s < o->seeds; ++s)
      for (int c = 0; c < 2; ++c) {
        const Layer l = random_layer(static_cast<uint32_t>(100 + s), c == 0 ? 0 : 2);
        const std::vector<double> ref = direct_correlate(l.xd.data(), l.wd.data(), l.I, l.H, l.W, l.O, false);
        for (Row& r : rows) {
          const std::vector<float> y =
              r.m == 0 ? direct_correlate(l.xf.data(), l.wf.data(), l.I, l.H, l.W, l.O, r.bf16)
                       : winograd_correlate(l.xf.data(), l.wf.data(), l.I, l.H, l.W, l.O, r.m, r.bf16);
          r.err[c] = std::max(r.err[c], nn::accuracy::err_over_rms(y, ref));
        }
      }
    constexpr double kDirectBound = 1e-2, kWinogradBound = 1.5e-2;  // bf16_test.cpp's forward bounds
    if (o->json) {
      nlohmann::json j{{"seeds", o->seeds},
                       {"channels", kChannels},
                       {"side", kSide},
                       {"direct_bound", kDirectBound},
                       {"winograd_variant_bound", kWinogradBound},
                       {"rows", nlohmann::json::array()}};
      for (const Row& r : rows)
        j["rows"].push_back({{"kernel", r.name}, {"tile", r.m}, {"bf16", r.bf16}, {"products_per_output", r.products},
                             {"conv_err_over_rms", r.err[0]}, {"deconv_err_over_rms", r.err[1]}});
      std::cout << j.dump(2) << "\n";
      return;
    }
    std::printf("rcac-bench winograd-error — worst forward error / RMS over %d random %d→%d layers at %dx%d "
                "(scalar models, fp32 transforms and sums)\n%-32s %9s %10s %10s %10s  %s\n",
                o->seeds, kChannels, kChannels, kSide, kSide, "kernel", "products", "conv", "deconv", "x direct",
                "bounds");
    const double direct = std::max(rows.front().err[0], rows.front().err[1]);
    for (const Row& r : rows) {
      const double worst = std::max(r.err[0], r.err[1]);
      const char* verdict = !r.bf16                     ? ""
                            : worst <= kDirectBound     ? "meets 1e-2"
                            : worst <= kWinogradBound   ? "meets 1.5e-2 only"
                                                        : "fails both";
      std::printf("%-32s %9.2f %10.3g %10.3g %10.3g  %s\n", r.name.c_str(), r.products, r.err[0], r.err[1],
                  worst / direct, verdict);
    }
    std::printf("products: multiplies per output and input channel (direct 9). Bounds: the direct bf16 kernel's "
                "%.0e and the bf16 Winograd variant's %.1e forward bounds of bf16_test.cpp (held on its own seed).\n",
                kDirectBound, kWinogradBound);
  });
}

}  // namespace rcac::bench
