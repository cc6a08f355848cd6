// adam.h — Adam over one arena's parameter block (PyTorch's torch.optim.Adam, amsgrad off), with optional
// coupled L2 weight decay (g ← g + λ·p, as SAC-AE's decoder uses). Its state (m, v, step) is one block too.
// Also the soft target update. Never allocates after construction.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace rcac::nn {

struct AdamConfig {
  double lr = 1e-3;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-8;
  double weight_decay = 0.0;
};

template <class T>
class Adam {
 public:
  Adam(size_t n, const AdamConfig& config) : config_(config), m_(n, T(0)), v_(n, T(0)) {}
  void step(std::span<T> params, std::span<const T> grads);
  int64_t steps() const { return t_; }
  const AdamConfig& config() const { return config_; }
  void set_lr(double lr) { config_.lr = lr; }
  std::span<T> m() { return m_; }
  std::span<T> v() { return v_; }
  std::span<const T> m() const { return m_; }
  std::span<const T> v() const { return v_; }
  void set_steps(int64_t t) { t_ = t; }

 private:
  AdamConfig config_;
  std::vector<T> m_, v_;
  int64_t t_ = 0;
};

// target ← τ·source + (1 − τ)·target, element-wise over one block.
template <class T>
void soft_update(std::span<T> target, std::span<const T> source, double tau);

}  // namespace rcac::nn
