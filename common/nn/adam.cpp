// adam.cpp — PyTorch's Adam update order: bias corrections c1 = 1 − β1^t, c2 = 1 − β2^t;
// p ← p − (lr / c1) · m / (√v / √c2 + ε).
#include "common/nn/adam.h"

#include <cmath>
#include <stdexcept>

namespace rcac::nn {

template <class T>
void Adam<T>::step(std::span<T> params, std::span<const T> grads) {
  if (params.size() != m_.size() || grads.size() != m_.size())
    throw std::invalid_argument("Adam::step: block size differs from the optimiser's");
  ++t_;
  const T b1 = T(config_.beta1), b2 = T(config_.beta2), wd = T(config_.weight_decay), eps = T(config_.eps);
  const double c1 = 1.0 - std::pow(config_.beta1, static_cast<double>(t_));
  const double c2 = 1.0 - std::pow(config_.beta2, static_cast<double>(t_));
  const T step_size = T(config_.lr / c1);
  const T sqrt_c2 = T(std::sqrt(c2));
  T* p = params.data();
  const T* g = grads.data();
  T* m = m_.data();
  T* v = v_.data();
  const size_t n = m_.size();
#pragma omp parallel for simd schedule(static) if (n > (1u << 16))
  for (size_t i = 0; i < n; ++i) {
    const T gi = g[i] + wd * p[i];
    m[i] = b1 * m[i] + (T(1) - b1) * gi;
    v[i] = b2 * v[i] + (T(1) - b2) * gi * gi;
    p[i] -= step_size * m[i] / (std::sqrt(v[i]) / sqrt_c2 + eps);
  }
}

template <class T>
void soft_update(std::span<T> target, std::span<const T> source, double tau) {
  if (target.size() != source.size()) throw std::invalid_argument("soft_update: blocks differ in size");
  const T a = T(tau), b = T(1.0 - tau);
  const size_t n = target.size();
#pragma omp parallel for simd schedule(static) if (n > (1u << 16))
  for (size_t i = 0; i < n; ++i) target[i] = a * source[i] + b * target[i];
}

template class Adam<float>;
template class Adam<double>;
template void soft_update<float>(std::span<float>, std::span<const float>, double);
template void soft_update<double>(std::span<double>, std::span<const double>, double);

}  // namespace rcac::nn
