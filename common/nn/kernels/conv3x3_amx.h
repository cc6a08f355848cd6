// conv3x3_amx.h — the stride-1 3×3 valid correlation (avx512::conv3x3_valid's meaning) on AMX tiles: bf16
// operands (rounded to nearest even, bf16.h), fp32 accumulation in the tile registers. The input goes to a
// channels-last bf16 copy on the virtual grid (outputs on the input's row pitch), so that for every tap one tile
// load reads 16 positions × 32 channels; weights are packed as the tiles' pair-interleaved B operand. Internal to
// common/nn (conv3x3_bf16.cpp dispatches to it); never call it unless available() said yes.
#pragma once

#include <cstddef>

namespace rcac::nn::bf16::amx {

// The CPU has AMX-TILE and AMX-BF16 and the kernel let this process use tile data (asked once, on first call).
bool available();

// packed: [ceil(O/32)][9][ceil(I/32)][2][16 pairs][16][2] bf16 (sizes in floats). transpose_flip as
// avx512::pack_kernel.
size_t packed_size(int O, int I);
void pack_kernel(float* packed, const float* w, int A, int B, bool transpose_flip);

// Working memory of one call (floats), the calling thread's own.
size_t work_size(int I, int H, int W, int pad);
// out: O planes of (H + 2·pad − 2)×(W + 2·pad − 2); in: I planes of H×W, read as if zero-padded by `pad` on every
// side. Only output channels [8·block_begin, 8·block_end) are stored (block_end < 0: all). relu, gate and bias as
// avx512::conv3x3_valid.
void conv3x3_valid(float* out, const float* in, const float* packed, const float* bias, int I, int H, int W, int pad,
                   int O, float* work, int block_begin = 0, int block_end = -1, bool relu = false,
                   const float* gate = nullptr);

// The stride-2 first layer on the phase planes of avx512::to_phases (H×W the unsplit size); work: s2_work_size.
size_t s2_work_size(int I, int H, int W);
void conv3x3_s2(float* out, const float* phases, const float* packed, const float* bias, int I, int H, int W, int O,
                float* work, int block_begin = 0, int block_end = -1, bool relu = false);

// The weight gradients (avx512::corr3x3_wgrad / corr3x3_s2_wgrad, dK accumulated). work: wgrad_work_size with
// (pitch, max_off, groups) = (OW + 2, 2·(OW + 2) + 2, 1) for stride 1, ((W + 1)/2, (W + 1)/2 + 1, 4) for stride 2.
size_t wgrad_work_size(int na, int nb, int OH, int OW, int pitch, int max_off, int groups);
void corr3x3_wgrad(float* dK, const float* A, const float* B, int na, int nb, int OH, int OW, float* work);
void corr3x3_s2_wgrad(float* dK, const float* A, const float* phases, int na, int nb, int H, int W, float* work);

}  // namespace rcac::nn::bf16::amx
