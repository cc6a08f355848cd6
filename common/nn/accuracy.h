// accuracy.h — how a float result is held against its double reference by the bf16 kernel tests and `rcac-bench
// winograd-error`: the worst error over the reference's RMS, the cosine of the two, and the bf16 mode's forward
// bounds. Never changes the vectors it reads; throws on vectors of different sizes or all-zero ones it would divide
// by; not used by a layer.
#pragma once

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace rcac::nn::accuracy {

// The bf16 mode's forward bounds on err_over_rms (kernels/bf16_test.cpp and gemm_bf16_test.cpp hold every bf16
// forward pass to them on their random layers; gradients are held to cosines): the direct kernels' and the bf16
// Winograd variant's.
constexpr double kBf16ForwardBound = 1e-2;
constexpr double kBf16WinogradForwardBound = 1.5e-2;

inline void check_sizes(const std::vector<float>& f, const std::vector<double>& d) {
  if (f.size() != d.size() || d.empty()) throw std::invalid_argument("accuracy: vectors of different or no size");
}

// The RMS of d (not empty, not all zeros).
inline double rms(const std::vector<double>& d) {
  double ss = 0;
  for (double v : d) ss += v * v;
  if (ss == 0) throw std::invalid_argument("accuracy: the reference is all zeros");
  return std::sqrt(ss / d.size());
}

// max |f − d| over the RMS of d.
inline double err_over_rms(const std::vector<float>& f, const std::vector<double>& d) {
  check_sizes(f, d);
  double worst = 0;
  const double rms = accuracy::rms(d);
  for (size_t i = 0; i < d.size(); ++i) worst = std::max(worst, std::abs(f[i] - d[i]));
  return worst / rms;
}

inline double cosine(const std::vector<float>& f, const std::vector<double>& d) {
  check_sizes(f, d);
  double fd = 0, ff = 0, dd = 0;
  for (size_t i = 0; i < d.size(); ++i) fd += f[i] * d[i], ff += double(f[i]) * f[i], dd += d[i] * d[i];
  if (ff == 0 || dd == 0) throw std::invalid_argument("accuracy: the cosine of an all-zero vector");
  return fd / std::sqrt(ff * dd);
}

}  // namespace rcac::nn::accuracy
