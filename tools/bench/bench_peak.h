// bench_peak.h — `rcac-bench peak`: this machine's multiply-add rates from the register-only loops of
// peak_loops.h, per core and on every thread at once; and the two rates rcac-bench nn divides each layer by.
#pragma once

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

namespace rcac::bench {

struct PeakRate {
  std::string name, instruction;
  bool bf16 = false;
  double one_thread = 0;  // GFLOP/s
  double threads = 0;     // GFLOP/s with `nthreads` threads each running the loop
  int nthreads = 1;
};
// Times every loop this build and CPU have (about `seconds` each, best of several runs).
std::vector<PeakRate> measure_peaks(int nthreads, double seconds = 0.25);
// The fp32 FMA and bf16 dot-product rates on `nthreads` threads (0 where absent), from measure_peaks' list.
double fp32_peak(const std::vector<PeakRate>& p);
double bf16_peak(const std::vector<PeakRate>& p);

void add_peak_command(CLI::App& app);

}  // namespace rcac::bench
