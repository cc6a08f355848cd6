// layer_norm.cpp — row-wise LayerNorm; rows are few (the batch) and D small (50), so it runs single-threaded.
#include "common/nn/layer_norm.h"

#include <cmath>

namespace rcac::nn {

template <class T>
void layer_norm_forward(T* out, T* mean, T* rstd, const T* in, const T* gamma, const T* beta, int rows, int D) {
  for (int r = 0; r < rows; ++r) {
    const T* x = in + static_cast<size_t>(r) * D;
    T m = 0;
    for (int i = 0; i < D; ++i) m += x[i];
    m /= D;
    T v = 0;
    for (int i = 0; i < D; ++i) v += (x[i] - m) * (x[i] - m);
    v /= D;
    const T s = T(1) / std::sqrt(v + T(1e-5));
    mean[r] = m;
    rstd[r] = s;
    T* o = out + static_cast<size_t>(r) * D;
    for (int i = 0; i < D; ++i) o[i] = (x[i] - m) * s * gamma[i] + beta[i];
  }
}

template <class T>
void layer_norm_backward(T* din, T* dgamma, T* dbeta, const T* dout, const T* in, const T* mean, const T* rstd,
                         const T* gamma, int rows, int D) {
  for (int r = 0; r < rows; ++r) {
    const T* x = in + static_cast<size_t>(r) * D;
    const T* g = dout + static_cast<size_t>(r) * D;
    const T m = mean[r], s = rstd[r];
    // With xhat = (x − m)s and gx = g·gamma: dx = s·(gx − mean(gx) − xhat·mean(gx·xhat)).
    T mean_gx = 0, mean_gx_xhat = 0;
    for (int i = 0; i < D; ++i) {
      const T xhat = (x[i] - m) * s;
      const T gx = g[i] * gamma[i];
      mean_gx += gx;
      mean_gx_xhat += gx * xhat;
      dgamma[i] += g[i] * xhat;
      dbeta[i] += g[i];
    }
    mean_gx /= D;
    mean_gx_xhat /= D;
    if (din) {
      T* dx = din + static_cast<size_t>(r) * D;
      for (int i = 0; i < D; ++i) {
        const T xhat = (x[i] - m) * s;
        dx[i] = s * (g[i] * gamma[i] - mean_gx - xhat * mean_gx_xhat);
      }
    }
  }
}

template void layer_norm_forward<float>(float*, float*, float*, const float*, const float*, const float*, int, int);
template void layer_norm_forward<double>(double*, double*, double*, const double*, const double*, const double*, int,
                                         int);
template void layer_norm_backward<float>(float*, float*, float*, const float*, const float*, const float*,
                                         const float*, const float*, int, int);
template void layer_norm_backward<double>(double*, double*, double*, const double*, const double*, const double*,
                                          const double*, const double*, int, int);

}  // namespace rcac::nn
