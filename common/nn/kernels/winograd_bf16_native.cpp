// winograd_bf16_native.cpp — the bf16 Winograd products on the CPU's own dot product (vdpbf16ps). Built with
// -mavx512bf16; winograd_bf16.cpp calls it only after bf16::impl() said the CPU runs it. Nothing else may be
// compiled into this file: every instruction in it may be one an older CPU lacks.
#include "common/nn/kernels/winograd_bf16_kernels.h"

#if !defined(__AVX512BF16__)
#error "winograd_bf16_native.cpp must be built with -mavx512bf16"
#endif

namespace rcac::nn::bf16::native {

void winograd_products(float* M, const uint32_t* V2, size_t v2plane, const uint32_t* U2, int I2, int OB, int ob0,
                       int ob1, int tpad, int t0) {
  bf16::winograd_products<NativeDot>(M, V2, v2plane, U2, I2, OB, ob0, ob1, tpad, t0);
}

}  // namespace rcac::nn::bf16::native
