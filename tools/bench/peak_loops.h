// peak_loops.h — register-only loops that measure this CPU's own multiply-add rates (rcac-bench peak, and the
// shares of rcac-bench nn's layer table): fp32 FMAs (vfmadd231ps) and bf16 dot products (vdpbf16ps), 24 independent
// accumulators each, and the bf16 dot product fed as the direct conv kernel feeds it (operands loaded from L1).
// Benchmarks only: never on a training path; a loop never runs where the CPU lacks its instruction.
#pragma once

#include <string>
#include <vector>

namespace rcac::bench {

struct PeakLoop {
  std::string name;         // what the loop does
  std::string instruction;  // the multiply-add it times
  double flops_per_step;    // FLOPs of one step of the loop (2 per multiply-add)
  bool bf16;                // needs AVX512-BF16
  double (*run)(long steps);  // runs `steps` steps; returns a value that depends on every result (kept alive)
};

// The loops this build has (empty without AVX-512).
std::vector<PeakLoop> peak_loops();

}  // namespace rcac::bench
