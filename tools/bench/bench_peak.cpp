// bench_peak.cpp — times the loops of peak_loops.h on one thread and on every thread at once and prints the rates
// (table or JSON). Never asserts a rate; never runs a bf16 loop where the CPU lacks AVX512-BF16.
#include "tools/bench/bench_peak.h"

#include <nlohmann/json.hpp>
#include <omp.h>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>

#include "common/nn/bf16.h"
#include "tools/bench/bench_common.h"
#include "common/nn/kernels/conv3x3_avx512.h"
#include "tools/bench/peak_loops.h"

namespace rcac::bench {

namespace {
volatile double g_sink = 0;  // every loop's result lands here: no loop is optimised away

// GFLOP/s of `loop` on nt threads at once: the best of repeated runs of about `seconds` in all.
double rate_of(const PeakLoop& loop, int nt, double seconds) {
  long steps = 1 << 16;
  for (;;) {  // grow the run until one takes ≥ 20 ms
    const double t0 = now_s();
    g_sink = g_sink + loop.run(steps);
    if (now_s() - t0 >= 0.02 || steps > (1L << 40)) break;
    steps *= 2;
  }
  double best = 0;
  const double end = now_s() + seconds;
  do {
    double t = 0;
#pragma omp parallel num_threads(nt)
    {
#pragma omp barrier
      const double t0 = now_s();
      const double v = loop.run(steps);
#pragma omp barrier
#pragma omp master
      t = now_s() - t0;
#pragma omp critical
      g_sink = g_sink + v;
    }
    best = std::max(best, loop.flops_per_step * steps * nt / t * 1e-9);
  } while (now_s() < end);
  return best;
}
}  // namespace

std::vector<PeakRate> measure_peaks(int nthreads, double seconds) {
  std::vector<PeakRate> out;
  for (const PeakLoop& l : peak_loops()) {
    if (l.bf16 && !nn::bf16::missing_isa().empty()) continue;
    PeakRate r{l.name, l.instruction, l.bf16};
    r.nthreads = nthreads;
    r.one_thread = rate_of(l, 1, seconds);
    r.threads = nthreads == 1 ? r.one_thread : rate_of(l, nthreads, seconds);
    out.push_back(r);
  }
  return out;
}

double fp32_peak(const std::vector<PeakRate>& p) {
  for (const auto& r : p)
    if (r.instruction == "vfmadd231ps") return r.threads;
  return 0;
}
double bf16_peak(const std::vector<PeakRate>& p) {
  for (const auto& r : p)
    if (r.instruction == "vdpbf16ps") return r.threads;  // the first bf16 loop: registers only
  return 0;
}

void add_peak_command(CLI::App& app) {
  struct Options {
    int threads = 2;
    double seconds = 0.5;
    bool json = false;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("peak", "this CPU's fp32 FMA and bf16 dot-product rates from register-only loops");
  cmd->add_option("--threads", o->threads, "threads for the all-threads rate")->check(CLI::Range(1, 256));
  cmd->add_option("--seconds", o->seconds, "time per loop and thread count")->check(CLI::Range(0.05, 60.0));
  cmd->add_flag("--json", o->json, "print one JSON object");
  cmd->callback([o] {
    const std::vector<PeakRate> p = measure_peaks(o->threads, o->seconds);
    if (p.empty())
      throw std::runtime_error(nn::avx512::built() ? "this CPU (" + machine_line() + ") has no AVX-512: no loop to time"
                                                   : "this build has no AVX-512 loops to time (a GCC x86-64 build has)");
    const double base = p.front().one_thread;
    if (o->json) {
      nlohmann::json j{{"machine", machine_line()}, {"threads", o->threads}, {"loops", nlohmann::json::array()}};
      for (const auto& r : p)
        j["loops"].push_back({{"loop", r.name}, {"instruction", r.instruction}, {"gflop_per_s_1_thread", r.one_thread},
                              {"gflop_per_s_threads", r.threads}, {"over_fp32_fma", r.one_thread / base}});
      std::cout << j.dump(2) << "\n";
      return;
    }
    std::printf("rcac-bench peak — %s\n%-100s %12s %14s %9s\n", machine_line().c_str(), "loop", "1 thread",
                (std::to_string(o->threads) + " threads").c_str(), "/ fp32");
    for (const auto& r : p)
      std::printf("%-100s %7.0f GF/s %9.0f GF/s %8.2fx\n", (r.name + " [" + r.instruction + "]").c_str(),
                  r.one_thread, r.threads, r.one_thread / base);
    if (nn::bf16::missing_isa().empty() == false)
      std::printf("(no bf16 loops: %s)\n", nn::bf16::missing_isa().c_str());
  });
}

}  // namespace rcac::bench
