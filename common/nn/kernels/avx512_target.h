// avx512_target.h — the markers of the AVX-512 code regions of this folder. The kernels are compiled for AVX-512
// whatever -march the build uses (the cluster preset's baseline has none), and run only where avx512::available()
// (conv3x3_avx512.h) says this CPU has it, so one build serves every node. A region compiles the functions defined
// inside it for the ISA it names; everything outside stays on the build's baseline.
//
// Never include a header into a region that code outside the kernels also includes (the standard library, Eigen,
// conv3x3_avx512.h, bf16.h, parallel.h): an inline function of it that the compiler keeps out of line would be
// AVX-512 code under the same name as the baseline copy, and the linker may hand either to any caller. So a file
// includes every such header first, then opens its region. tests/tools/portable_build_test.py checks the
// objects for it. (In C++ GCC does not define __AVX512F__ inside a region: test RCAC_KERNELS_AVX512 instead.)
#pragma once

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)  // GCC: Clang has no #pragma GCC target
#define RCAC_KERNELS_AVX512 1
#define RCAC_PRAGMA(x) _Pragma(#x)
// x86-64-v4's AVX-512 subsets (F, BW, DQ, VL, CD) with the v3 extensions under them.
#define RCAC_AVX512_BEGIN \
  RCAC_PRAGMA(GCC push_options) \
  RCAC_PRAGMA(GCC target("avx2,fma,f16c,bmi,bmi2,lzcnt,popcnt,movbe,avx512f,avx512bw,avx512dq,avx512vl,avx512cd"))
// Within an AVX-512 region or opened before one: adds AVX512-BF16 (the native dot product and conversions).
#define RCAC_BF16_BEGIN RCAC_PRAGMA(GCC push_options) RCAC_PRAGMA(GCC target("avx512bf16"))
// Adds the AMX tile instructions.
#define RCAC_AMX_BEGIN RCAC_PRAGMA(GCC push_options) RCAC_PRAGMA(GCC target("avx512bf16,amx-tile,amx-bf16"))
#define RCAC_REGION_END RCAC_PRAGMA(GCC pop_options)
#endif
