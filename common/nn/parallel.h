// parallel.h — the OpenMP conventions of the NN code: a fixed thread count (config or OMP_NUM_THREADS) and a
// static split of a range into per-thread blocks, so the same inputs and thread count give bit-identical
// results. Never use dynamic scheduling or atomics for floating-point reductions in nn/.
#pragma once

#include <omp.h>
#include <xmmintrin.h>

#include <algorithm>

namespace rcac::nn {

// Flush-to-zero and denormals-are-zero in the calling thread and every OpenMP thread. Adam moments of weights
// that get no gradient (dead ReLU units) decay into the denormal range, where each operation costs ~100 cycles:
// this made Adam 40 % of a state-SAC update. Values below 1e-38 change no result we report.
inline void flush_denormals() {
  constexpr unsigned kFtzDaz = 0x8040;  // MXCSR bits 15 (FTZ) and 6 (DAZ)
  _mm_setcsr(_mm_getcsr() | kFtzDaz);
#pragma omp parallel
  _mm_setcsr(_mm_getcsr() | kFtzDaz);
}

// Sets the number of threads the NN code uses (n <= 0: keep OpenMP's default, i.e. OMP_NUM_THREADS), and turns
// on flush_denormals() for them.
inline void set_threads(int n) {
  if (n > 0) omp_set_num_threads(n);
  flush_denormals();
}
inline int threads() { return omp_get_max_threads(); }

// The [begin, end) block of `n` items that thread `t` of `nt` owns: contiguous, deterministic.
struct Block {
  int begin, end;
};
inline Block block_of(int n, int t, int nt) {
  const int base = n / nt, extra = n % nt;
  const int begin = t * base + std::min(t, extra);
  return {begin, begin + base + (t < extra ? 1 : 0)};
}

}  // namespace rcac::nn
