// conv3x3_bf16.h — the bf16 forms of the 3×3 kernels of conv3x3_avx512.h (same shapes and meaning): operands
// rounded to bf16 (bf16.h), products accumulated in float, outputs and weight gradients in float. The entry points
// valid / s2 / wgrad / s2_wgrad (with pack_valid and the *_work_size functions) run on the implementation
// bf16::impl() names: AMX tiles (conv3x3_amx.h), or the dot-product kernels below, on inputs stored as channel
// pairs (one 32-bit word holds the bf16 values of channels 2c (low half) and 2c+1 (high half) at one position, so
// that one vdpbf16ps multiplies two input channels at once; an odd last channel pairs with 0) and, for the weight
// gradient, A transposed and paired along x within each row, B as bf16 planes. Every entry point converts its own
// float inputs; callers keep only float tensors. Never reads outside its inputs. Deterministic: a fixed summation
// order per implementation; native and emulated dot products sum in the same order.
#pragma once

#include <cstddef>

namespace rcac::nn::bf16 {

// The stride-1 valid correlation of float input (I planes H×W, read as zero-padded by pad ∈ {0, 2}) with the
// weights packed by pack_valid — on AMX tiles or on the dot products, as bf16::impl() says: the packing and the
// work size (floats, the calling thread's own) follow the implementation chosen when they are asked for.
size_t valid_packed_size(int O, int I);
void pack_valid(float* packed, const float* w, int A, int B, bool transpose_flip);
size_t valid_work_size(int I, int H, int W, int pad, int O);
void valid(float* out, const float* in, const float* packed, const float* bias, int I, int H, int W, int pad, int O,
           float* work, int block_begin = 0, int block_end = -1, bool relu = false, const float* gate = nullptr);

// The stride-2 first layer on avx512::to_phases planes (H×W the unsplit size), packed by pack_valid.
size_t s2_work_size(int I, int H, int W, int O);
void s2(float* out, const float* phases, const float* packed, const float* bias, int I, int H, int W, int O,
        float* work, int block_begin = 0, int block_end = -1, bool relu = false);
// The weight gradients, dK accumulated: stride 1 as avx512::corr3x3_wgrad, stride 2 as corr3x3_s2_wgrad.
size_t wgrad_work_size(int na, int nb, int OH, int OW);
void wgrad(float* dK, const float* A, const float* B, int na, int nb, int OH, int OW, float* work);
size_t s2_wgrad_work_size(int na, int nb, int H, int W);
void s2_wgrad(float* dK, const float* A, const float* phases, int na, int nb, int H, int W, float* work);

// The dot-product kernels' own forms, below. packed: [ceil(O/8)][ceil(I/2)][9][8] 32-bit pairs (sizes in floats);
// transpose_flip as avx512::pack_kernel.
size_t packed_size(int O, int I);
void pack_kernel(float* packed, const float* w, int A, int B, bool transpose_flip);

// C float planes of `plane` elements each, `stride` apart, as ceil(C/2) paired planes (pairs_size floats).
size_t pairs_size(int C, size_t plane);
void to_pairs(float* pairs, const float* src, int C, size_t plane, size_t stride);
// The same with src (C planes of H×W) zero-padded by 2 on every side: planes of (H+4)×(W+4).
size_t padded_pairs_size(int C, int H, int W);
void pad2_pairs(float* pairs, const float* src, int C, int H, int W);

// As avx512::conv3x3_valid, with `pairs` from to_pairs (plane H×W) or pad2_pairs; temp: avx512::conv_temp_size.
void conv3x3_valid(float* out, const float* pairs, const float* packed, const float* bias, int I, int H, int W, int O,
                   float* temp, int block_begin = 0, int block_end = -1, bool relu = false,
                   const float* gate = nullptr);
// As avx512::conv3x3_s2, with the phase planes of avx512::to_phases paired: to_pairs(pairs, phases, I,
// 4·PH·PW, 4·PH·PW). temp: avx512::conv_s2_temp_size.
void conv3x3_s2(float* out, const float* pairs, const float* packed, const float* bias, int I, int H, int W, int O,
                float* temp, int block_begin = 0, int block_end = -1, bool relu = false);

// As avx512::corr3x3_wgrad / corr3x3_s2_wgrad (dK accumulated). scratch: wgrad_temp_size floats; b16:
// b16_size(nb, plane of B) floats, where B (or the phases) is stored as bf16.
size_t wgrad_temp_size(int na, int OH, int OW);
size_t b16_size(int nb, size_t bplane);
void corr3x3_wgrad(float* dK, const float* A, const float* B, int na, int nb, int OH, int OW, float* scratch,
                   float* b16);
void corr3x3_s2_wgrad(float* dK, const float* A, const float* phases, int na, int nb, int H, int W, float* scratch,
                      float* b16);

}  // namespace rcac::nn::bf16
