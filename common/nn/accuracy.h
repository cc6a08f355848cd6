// accuracy.h — the two measures a float result is held against its double reference by (the bf16 kernel tests and
// `rcac-bench winograd-error`): the worst error over the reference's RMS, and the cosine of the two. Never changes
// the vectors it reads; not used by a layer.
#pragma once

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace rcac::nn::accuracy {

// The bf16 mode's forward bounds (kernels/bf16_test.cpp holds every bf16 pass to them on its random layers):
// the direct kernels' and the bf16 Winograd variant's.
constexpr double kBf16ForwardBound = 1e-2;
constexpr double kBf16WinogradForwardBound = 1.5e-2;

inline void check_sizes(const std::vector<float>& f, const std::vector<double>& d) {
  if (f.size() != d.size() || d.empty()) throw std::invalid_argument("accuracy: vectors of different or no size");
}

// max |f − d| over the RMS of d (d not all zero).
inline double err_over_rms(const std::vector<float>& f, const std::vector<double>& d) {
  check_sizes(f, d);
  double ss = 0, worst = 0;
  for (double v : d) ss += v * v;
  const double rms = std::sqrt(ss / d.size());
  for (size_t i = 0; i < d.size(); ++i) worst = std::max(worst, std::abs(f[i] - d[i]));
  return worst / rms;
}

inline double cosine(const std::vector<float>& f, const std::vector<double>& d) {
  check_sizes(f, d);
  double fd = 0, ff = 0, dd = 0;
  for (size_t i = 0; i < d.size(); ++i) fd += f[i] * d[i], ff += double(f[i]) * f[i], dd += d[i] * d[i];
  return fd / std::sqrt(ff * dd);
}

}  // namespace rcac::nn::accuracy
