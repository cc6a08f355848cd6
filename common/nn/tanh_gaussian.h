// tanh_gaussian.h — SAC-AE's squashed Gaussian policy head. From the MLP output [μ | x] (B×2A) and noise ε:
//   log σ = lo + ½(hi − lo)·(tanh(x) + 1)   (log σ mapped into [lo, hi], SAC-AE: [−10, 2])
//   u = μ + σ·ε,  a = tanh(u)
//   log π = Σ(−½ε² − log σ) − ½·log(2π)·A − Σ log(relu(1 − a²) + 1e-6)
// and the deterministic action tanh(μ). Backward takes dL/da and dL/dlog π and writes dL/d[μ | x].
#pragma once

namespace rcac::nn {

struct TanhGaussianShape {
  int batch, action;
  double log_std_min = -10.0, log_std_max = 2.0;
};

// mlp_out: B×2A (μ then x per row). eps: B×A (may be null: deterministic, a = tanh(μ), log π not computed).
// Saves log_std (B×A) for the backward pass.
template <class T>
void tanh_gaussian_forward(T* action, T* log_pi, T* log_std, const T* mlp_out, const T* eps,
                           const TanhGaussianShape& s);
// dmlp_out is overwritten. d_action: B×A (may be null), d_log_pi: B (may be null).
template <class T>
void tanh_gaussian_backward(T* dmlp_out, const T* d_action, const T* d_log_pi, const T* mlp_out, const T* eps,
                            const T* action, const T* log_std, const TanhGaussianShape& s);

}  // namespace rcac::nn
