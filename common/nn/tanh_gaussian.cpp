// tanh_gaussian.cpp — forward and hand-derived backward of the squashed Gaussian head. Follows SAC-AE's
// gaussian_logprob and squash (sac_ae.py), including relu(1 − a²) + 1e-6 inside the log.
#include "common/nn/tanh_gaussian.h"

#include <cmath>

namespace rcac::nn {

template <class T>
void tanh_gaussian_forward(T* action, T* log_pi, T* log_std, const T* mlp_out, const T* eps,
                           const TanhGaussianShape& s) {
  const int A = s.action;
  const T half_log_2pi = T(0.5 * std::log(2.0 * 3.14159265358979323846));
  for (int n = 0; n < s.batch; ++n) {
    const T* mu = mlp_out + static_cast<size_t>(n) * 2 * A;
    const T* x = mu + A;
    T* a = action + static_cast<size_t>(n) * A;
    T* ls = log_std + static_cast<size_t>(n) * A;
    T lp = 0;
    for (int j = 0; j < A; ++j) {
      ls[j] = T(s.log_std_min) + T(0.5 * (s.log_std_max - s.log_std_min)) * (std::tanh(x[j]) + T(1));
      if (!eps) {
        a[j] = std::tanh(mu[j]);
        continue;
      }
      const T e = eps[static_cast<size_t>(n) * A + j];
      a[j] = std::tanh(mu[j] + std::exp(ls[j]) * e);
      const T one_minus = T(1) - a[j] * a[j];
      lp += -T(0.5) * e * e - ls[j] - half_log_2pi - std::log((one_minus > T(0) ? one_minus : T(0)) + T(1e-6));
    }
    if (eps && log_pi) log_pi[n] = lp;
  }
}

template <class T>
void tanh_gaussian_backward(T* dmlp_out, const T* d_action, const T* d_log_pi, const T* mlp_out, const T* eps,
                            const T* action, const T* log_std, const TanhGaussianShape& s) {
  const int A = s.action;
  const T scale = T(0.5 * (s.log_std_max - s.log_std_min));
  for (int n = 0; n < s.batch; ++n) {
    const T* x = mlp_out + static_cast<size_t>(n) * 2 * A + A;
    T* dmu = dmlp_out + static_cast<size_t>(n) * 2 * A;
    T* dx = dmu + A;
    const T glp = d_log_pi ? d_log_pi[n] : T(0);
    for (int j = 0; j < A; ++j) {
      const size_t k = static_cast<size_t>(n) * A + j;
      const T a = action[k];
      const T one_minus = T(1) - a * a;
      T da = d_action ? d_action[k] : T(0);
      if (!eps) {  // a = tanh(μ)
        dmu[j] = da * one_minus;
        dx[j] = 0;
        continue;
      }
      // log π's squash term −log(relu(1 − a²) + 1e-6): d/da = 2a / (1 − a² + 1e-6) where 1 − a² > 0.
      if (one_minus > T(0)) da += glp * T(2) * a / (one_minus + T(1e-6));
      const T du = da * one_minus;
      dmu[j] = du;
      const T dls = du * eps[k] * std::exp(log_std[k]) - glp;  // u = μ + exp(log σ)·ε; log π has −log σ
      const T th = std::tanh(x[j]);
      dx[j] = dls * scale * (T(1) - th * th);
    }
  }
}

template void tanh_gaussian_forward<float>(float*, float*, float*, const float*, const float*,
                                           const TanhGaussianShape&);
template void tanh_gaussian_forward<double>(double*, double*, double*, const double*, const double*,
                                            const TanhGaussianShape&);
template void tanh_gaussian_backward<float>(float*, const float*, const float*, const float*, const float*,
                                            const float*, const float*, const TanhGaussianShape&);
template void tanh_gaussian_backward<double>(double*, const double*, const double*, const double*, const double*,
                                             const double*, const double*, const TanhGaussianShape&);

}  // namespace rcac::nn
