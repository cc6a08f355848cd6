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

// The stages of conv3x3_winograd, shared with its bf16 form (winograd_bf16.h), which replaces only the products.
namespace winograd {
constexpr int kTileBlock = 48;  // tiles per product block: 3 vectors
// V is laid out [16][I][tpad], each of the 16 transformed planes followed by one spare cache line: the input
// transform stores one vector to each of the 16 at once, and planes a multiple of 4 KiB apart would put all those
// stores in one L1 set. The products then read each plane as one contiguous block.
inline size_t v_plane(int I, int tpad) { return static_cast<size_t>(I) * tpad + 16; }
// Lanes per plane for T tiles: whole product blocks, plus one more so that a part of the image whose tiles start
// anywhere can still be read in whole blocks.
inline int tiles_pad(int T) { return (T + kTileBlock - 1) / kTileBlock * kTileBlock + kTileBlock; }
// V[xn][i][t] = (Bᵀ d B)[xn] of tiles t of tile rows [ty0, ty1) (AVX-512F builds only).
void input_transform(float* V, const float* in, int I, int H, int W, int pad, int ty0, int ty1, int TW, int tpad);
// Y = Aᵀ M A (+ bias, ReLU or gate) of tiles [t0, t_end) of output block ob, from M[xn][8][kTileBlock].
void output_transform(float* out, const float* M, int t0, int t_end, int ob, int O, int OH, int OW, int TW,
                      const float* bias, bool relu, const float* gate);
}  // namespace winograd

}  // namespace rcac::nn::avx512
