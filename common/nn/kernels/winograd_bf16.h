// winograd_bf16.h — the Winograd F(2×2, 3×3) stride-1 3×3 correlation with its products in bf16: the input and
// output transforms in fp32 exactly as avx512::conv3x3_winograd's, the transformed input V = Bᵀ d B and the
// transformed weights U = G g Gᵀ rounded to bf16 (pairs of input channels, as the direct bf16 kernels pair them),
// the 16 products per tile summed in fp32 on vdpbf16ps (or its emulation, bf16::impl()). 16 multiply-adds per tile
// and channel pair where the direct kernel needs 36. What it rounds are the transformed operands, not x and w: its
// results are not the direct bf16 kernel's, and its worst forward error is larger (0.0117 of the RMS measured,
// against the direct kernel's 1e-2 bound; F(2×2, 3×3) is the smallest Winograd tile, so no tile rounded once keeps
// that bound — `rcac-bench winograd-error` models the others):
// its tests hold it to 1.5e-2 and the gradients' cosine bound. Opt-in (bf16_kernel …/winograd/…).
// Never reads outside its inputs; deterministic (a fixed summation order).
#pragma once

#include <cstddef>

namespace rcac::nn::bf16 {

// U of avx512::pack_winograd, rounded to bf16 and paired along the input channels: [16][ceil(O/8)][ceil(I/2)][8]
// 32-bit words (sizes in floats).
size_t winograd_packed_size(int O, int I);
void pack_winograd(float* packed, const float* w, int A, int B, bool transpose_flip);

// As avx512::conv3x3_winograd, with `packed` from pack_winograd above; temp: winograd_temp_size floats.
size_t winograd_temp_size(int I, int H, int W, int O, int pad = 0);
void conv3x3_winograd(float* out, const float* in, const float* packed, const float* bias, int I, int H, int W, int O,
                      float* temp, int block_begin = 0, int block_end = -1, bool relu = false,
                      const float* gate = nullptr, int pad = 0, int part = 0, int parts = 1);

}  // namespace rcac::nn::bf16
