// bf16.h — the bfloat16 number format of the learner's mixed-precision mode: conversion from float by round to
// nearest even (the only rounding rcac uses; NaN stays NaN), widening back to float, and which implementation of
// the bf16 products this CPU can run. Products read bf16 operands and accumulate in float; nothing here ever
// stores a parameter, a gradient sum or an optimiser state in bf16.
#pragma once

#include <cstdint>
#include <cstring>
#include <string>

namespace rcac::nn {

// How a layer's products are computed: fp32 throughout, or bf16 operands with fp32 accumulation.
enum class Precision { kFp32, kBf16 };
const char* precision_name(Precision p);
// "fp32" or "bf16"; false for anything else.
bool parse_precision(const std::string& s, Precision* p);

// Which layers of a bf16 network run their products in bf16: the convolutions and the stride-1 deconvolutions
// (kConvs: the first bf16 mode, which ran the bf16 cells committed before it grew), or also the Linear layers on
// the conv features (39 200 wide at 84×84) and the last, strided deconvolution (kAll).
enum class Bf16Layers { kConvs, kAll };
const char* bf16_layers_name(Bf16Layers l);  // "convs" or "all"
bool parse_bf16_layers(const std::string& s, Bf16Layers* l);
// The layers `bf16_kernel: auto` rounds: kConvs, the one setting whose learning check tracked fp32 (on AMX,
// docs/results.md). On the AMD EPYC both settings' runs of that check drifted from the fp32 run alike (the kernel
// family or chance, not the layers, 2026-12-24), so kAll — 3–9 % faster there — runs only where a config names it.
Bf16Layers auto_bf16_layers();

namespace bf16 {

inline uint32_t float_bits(float x) {
  uint32_t u;
  std::memcpy(&u, &x, sizeof u);
  return u;
}

// The bf16 nearest to x, ties to even (its 16 bits). A NaN stays a quiet NaN (it is never rounded to ±Inf).
inline uint16_t round_bits(float x) {
  uint32_t u = float_bits(x);
  if ((u & 0x7fffffffu) > 0x7f800000u) return static_cast<uint16_t>((u >> 16) | 0x0040u);
  u += 0x7fffu + ((u >> 16) & 1u);
  return static_cast<uint16_t>(u >> 16);
}

inline float widen(uint16_t b) {
  const uint32_t u = static_cast<uint32_t>(b) << 16;
  float f;
  std::memcpy(&f, &u, sizeof f);
  return f;
}

// x rounded to the nearest bf16, as a float.
inline float round(float x) { return widen(round_bits(x)); }

// The implementations of the bf16 products: AMX tiles (tdpbf16ps; the stride-1 passes, the rest on the dot
// products), the CPU's AVX512-BF16 dot products (vdpbf16ps), or the dot products' data layout widened to float and
// multiplied with AVX-512F FMAs (emulation: any AVX-512 CPU, for tests). All three round the same operands.
enum class Impl { kAmx, kNative, kEmulated };

// Whether this build has the AVX-512 kernels and this CPU runs them (the bf16 mode needs them, native or emulated).
bool built();
// Whether this CPU executes AVX512-BF16 instructions (cpuid leaf 7, sub-leaf 1, EAX bit 5).
bool cpu_has_native();
// What `precision: bf16` lacks on this machine, for an error message ("" when it can run natively).
std::string missing_isa();
// Whether this CPU and kernel let rcac use AMX-BF16 tiles (asks the kernel for tile data once).
bool cpu_has_amx();
// Process-wide choice of implementation (AMX, else native, where the CPU has it; else emulated). Tests and
// benchmarks switch it; set_impl throws for an implementation this CPU lacks.
void set_impl(Impl i);
Impl impl();
// What impl() is until set_impl is called: this CPU's best (AMX, else native, else emulated). `auto` resolves to it.
Impl default_impl();
const char* impl_name(Impl i);
// How many product-kernel calls (a bf16 pass over one image's block of outputs or gradients) each implementation
// has run in this process, counted where the call is handed to it: a test sees which kernels really ran.
// The bf16 matrix product (kernels/gemm_bf16.h) runs on the dot products also where AMX is chosen, and counts as
// kNative there.
uint64_t kernel_calls(Impl i);
// Counts one product-kernel call of implementation i (the kernels' entry points call it).
void count_kernel_call(Impl i);

// The bf16 layers' stride-1 3×3 kernel (process-wide, as conv3x3_kernel() for fp32): direct (x and w rounded;
// kernels/conv3x3_bf16.h) or Winograd F(2×2, 3×3) (the transformed operands rounded; kernels/winograd_bf16.h).
enum class Variant { kDirect, kWinograd };
void set_variant(Variant v);
Variant variant();
const char* variant_name(Variant v);  // "direct" or "winograd"
bool parse_variant(const std::string& s, Variant* v);
// The variant `bf16_kernel: auto` runs with implementation i: the faster one, as docs/benchmarks.md measured it.
Variant auto_variant(Impl i);

}  // namespace bf16
}  // namespace rcac::nn
