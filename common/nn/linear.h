// linear.h — fully connected layer, PyTorch layout: out[B×O] = in[B×I] · Wᵀ + b, W is [O×I].
// With bf16 set, a float layer's three products round their operands to bf16 and sum in float.
// Backward accumulates into dw/db (+=) and overwrites din (din may be null). Threads split rows or columns
// statically, so results are bit-identical for a given thread count.
#pragma once

namespace rcac::nn {

struct LinearShape {
  int batch, in, out;
  bool bf16 = false;  // float layers: products on bf16 operands, summed in float (kernels/gemm_bf16.h)
};

template <class T>
void linear_forward(T* out, const T* in, const T* w, const T* b, const LinearShape& s);
template <class T>
void linear_backward(T* din, T* dw, T* db, const T* dout, const T* in, const T* w, const LinearShape& s);

// Batch-1 forward over transposed weights wt [I×O] that skips the inputs that are exactly zero (a ReLU's output is
// about half zeros), so it reads only the weight rows it needs: out = Σ_{i: x_i ≠ 0} x_i·wt[i] + b. Threads split
// the inputs and their partial sums (scratch: threads × sparse_stride(O)) are added in thread order: deterministic.
template <class T>
void linear_forward_sparse_t(T* out, const T* in, const T* wt, const T* b, int I, int O, T* scratch);
// Per-thread partial-sum stride: padded so two threads' sums never share a cache line.
inline int sparse_stride(int O) { return (O + 15) / 16 * 16 + 16; }

}  // namespace rcac::nn
