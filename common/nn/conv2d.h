// conv2d.h — 3×3 convolution, stride s, no padding, PyTorch layout: in [B, Cin, H, W], w [Cout, Cin, 3, 3],
// b [Cout], out [B, Cout, (H−3)/s+1, (W−3)/s+1]. AVX-512 kernels for float (kernels/conv_kernels.h), im2col + GEMM otherwise;
// samples split across threads.
// Backward accumulates into dw/db and overwrites din (din may be null: the first layer needs no input gradient).
#pragma once

#include "common/nn/scratch.h"

namespace rcac::nn {

struct Conv2dShape {
  int batch, in_c, in_h, in_w, out_c, stride;
  bool relu = false;  // forward only: out = max(0, conv(x)), fused into the store
  bool input_relu = false;  // backward only: the input came out of a ReLU, so din is zero where in ≤ 0
  bool bf16 = false;  // products on bf16 operands, accumulated in float (kernels/conv3x3_bf16.h; AVX-512 float layers)
  int out_h() const { return (in_h - 3) / stride + 1; }
  int out_w() const { return (in_w - 3) / stride + 1; }
  double flops_forward() const { return 2.0 * batch * out_c * in_c * 9.0 * out_h() * out_w(); }
};

// The float kernel behind every stride-1 3×3 pass (conv forward and input gradient, transposed-conv forward and
// input gradient) where AVX-512 is available: Winograd F(2×2, 3×3) by default, or the direct kernel. Process-wide;
// benchmarks and tests switch it to compare the two. Changing it does not repack frozen weights: freeze() again.
// kGemm: every conv layer on im2col + GEMM (the portable path, the only one on a CPU without AVX-512).
enum class Conv3x3Kernel { kWinograd, kDirect, kGemm };
void set_conv3x3_kernel(Conv3x3Kernel k);
Conv3x3Kernel conv3x3_kernel();
const char* conv3x3_kernel_name(Conv3x3Kernel k);

template <class T>
void conv2d_forward(T* out, const T* in, const T* w, const T* b, const Conv2dShape& s, Scratch<T>& ws);
template <class T>
void conv2d_backward(T* din, T* dw, T* db, const T* dout, const T* in, const T* w, const Conv2dShape& s,
                     Scratch<T>& ws);

}  // namespace rcac::nn
