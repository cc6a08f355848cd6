// layer_norm.h — LayerNorm over the last dimension D (PyTorch nn.LayerNorm(D), eps 1e-5, biased variance):
// out = (x − mean)·rstd·gamma + beta. Forward saves mean and rstd per row for the backward pass.
// Backward accumulates into dgamma/dbeta and overwrites din.
#pragma once

namespace rcac::nn {

template <class T>
void layer_norm_forward(T* out, T* mean, T* rstd, const T* in, const T* gamma, const T* beta, int rows, int D);
template <class T>
void layer_norm_backward(T* din, T* dgamma, T* dbeta, const T* dout, const T* in, const T* mean, const T* rstd,
                         const T* gamma, int rows, int D);

}  // namespace rcac::nn
