// activations.h — element-wise ReLU and tanh, forward and backward (from the saved output). In place is allowed
// (out == in, din == dout). Backward overwrites din.
#pragma once

#include <cmath>
#include <cstddef>

namespace rcac::nn {

template <class T>
inline void relu_forward(T* out, const T* in, size_t n) {
#pragma omp parallel for simd schedule(static) if (n > (1u << 16))
  for (size_t i = 0; i < n; ++i) out[i] = in[i] > T(0) ? in[i] : T(0);
}
// Uses the forward output y: dx = dy where y > 0.
template <class T>
inline void relu_backward(T* din, const T* dout, const T* out, size_t n) {
#pragma omp parallel for simd schedule(static) if (n > (1u << 16))
  for (size_t i = 0; i < n; ++i) din[i] = out[i] > T(0) ? dout[i] : T(0);
}

template <class T>
inline void tanh_forward(T* out, const T* in, size_t n) {
  for (size_t i = 0; i < n; ++i) out[i] = std::tanh(in[i]);
}
// Uses the forward output y: dx = dy·(1 − y²).
template <class T>
inline void tanh_backward(T* din, const T* dout, const T* out, size_t n) {
  for (size_t i = 0; i < n; ++i) din[i] = dout[i] * (T(1) - out[i] * out[i]);
}

}  // namespace rcac::nn
