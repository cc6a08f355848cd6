// linear.h — fully connected layer, PyTorch layout: out[B×O] = in[B×I] · Wᵀ + b, W is [O×I].
// Backward accumulates into dw/db (+=) and overwrites din (din may be null). Threads split rows or columns
// statically, so results are bit-identical for a given thread count.
#pragma once

namespace rcac::nn {

struct LinearShape {
  int batch, in, out;
};

template <class T>
void linear_forward(T* out, const T* in, const T* w, const T* b, const LinearShape& s);
template <class T>
void linear_backward(T* din, T* dw, T* db, const T* dout, const T* in, const T* w, const LinearShape& s);

}  // namespace rcac::nn
