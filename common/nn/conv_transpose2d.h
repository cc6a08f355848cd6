// conv_transpose2d.h — 3×3 transposed convolution, stride s, output padding p (< s), PyTorch layout:
// in [B, Cin, H, W], w [Cin, Cout, 3, 3], b [Cout], out [B, Cout, (H−1)s+3+p, (W−1)s+3+p]. It is Conv2d's
// adjoint: GEMM then col2im per sample. Backward accumulates into dw/db and overwrites din (din may be null).
#pragma once

#include "common/nn/scratch.h"

namespace rcac::nn {

struct ConvTranspose2dShape {
  int batch, in_c, in_h, in_w, out_c, stride, output_padding;
  bool relu = false;  // forward only: out = max(0, deconv(x)), fused into the store
  bool input_relu = false;  // backward only: the input came out of a ReLU, so din is zero where in ≤ 0
  bool bf16 = false;  // products on bf16 operands, accumulated in float (float layers: conv3x3_bf16.h at stride 1,
                      // gemm_bf16.h otherwise)
  int out_h() const { return (in_h - 1) * stride + 3 + output_padding; }
  int out_w() const { return (in_w - 1) * stride + 3 + output_padding; }
  double flops_forward() const { return 2.0 * batch * out_c * in_c * 9.0 * in_h * in_w; }
};

template <class T>
void conv_transpose2d_forward(T* out, const T* in, const T* w, const T* b, const ConvTranspose2dShape& s,
                              Scratch<T>& ws);
template <class T>
void conv_transpose2d_backward(T* din, T* dw, T* db, const T* dout, const T* in, const T* w,
                               const ConvTranspose2dShape& s, Scratch<T>& ws);

}  // namespace rcac::nn
