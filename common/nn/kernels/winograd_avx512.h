// winograd_avx512.h — the Winograd F(2×2, 3×3) form of avx512::conv3x3_valid (float only): the same valid 3×3
// correlation, computed per 2×2 output tile as Aᵀ[(G g Gᵀ) ⊙ (Bᵀ d B)]A with the channel sum done as 16 small
// matrix products, so it needs 16 multiply-adds per tile and channel pair where the direct kernel needs 36.
// Exact in exact arithmetic; in float its results differ from the direct kernel's by rounding only.
// Never reads outside its inputs (masked loads) and never writes outside the requested output channels.
#pragma once

#include <cstddef>

namespace rcac::nn::avx512 {

// Packs w, laid out [A][B][3][3], into U = G·w·Gᵀ as [16][ceil(O/8)][I][8] (the 4×4 transformed taps outermost).
// Without flip: O = A, I = B. With transpose_flip: O = B, I = A, taps rotated by 180° (as pack_kernel).
void pack_winograd(float* packed, const float* w, int A, int B, bool transpose_flip);
size_t winograd_packed_size(int O, int I);

// in: I planes of H×W, read as if surrounded by `pad` rows and columns of zeros (0, or 2 for the full
// correlation of a transposed conv or an input gradient, without a padded copy); out: O planes of
// (H+2·pad−2)×(W+2·pad−2). Other arguments as conv3x3_valid's; temp holds winograd_temp_size(I, H, W, O, pad)
// floats of the calling thread's own (transformed input and one block of products for every output channel). part / parts: only the part-th of
// `parts` equal bands of 2-row output tiles is computed (and only its input transformed), so threads can share one
// image without repeating work.
void conv3x3_winograd(float* out, const float* in, const float* packed, const float* bias, int I, int H, int W, int O,
                      float* temp, int block_begin = 0, int block_end = -1, bool relu = false,
                      const float* gate = nullptr, int pad = 0, int part = 0, int parts = 1);
size_t winograd_temp_size(int I, int H, int W, int O, int pad = 0);

}  // namespace rcac::nn::avx512
