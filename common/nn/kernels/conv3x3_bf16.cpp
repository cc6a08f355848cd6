// conv3x3_bf16.cpp — the bf16 conv entry points: weight packing, the emulated instantiations of
// conv3x3_bf16_kernels.h and conv3x3_bf16_layouts.h (round to nearest even, bf16.h) and the choice between them and
// the native ones (conv3x3_bf16_native.cpp). Never calls a native kernel unless the CPU said it has AVX512-BF16.
#include "common/nn/kernels/conv3x3_bf16.h"

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <stdexcept>

#include "common/nn/bf16.h"
#include "common/nn/kernels/conv3x3_amx.h"
#include "common/nn/kernel_choice.h"
#include "common/nn/kernels/conv3x3_avx512.h"
#include "common/nn/kernels/conv3x3_bf16_kernels.h"
#include "common/nn/kernels/conv3x3_bf16_layouts.h"

#if defined(__x86_64__)
#include <cpuid.h>
#endif

namespace rcac::nn {

const char* precision_name(Precision p) { return p == Precision::kBf16 ? "bf16" : "fp32"; }
bool parse_precision(const std::string& s, Precision* p) {
  if (s == "fp32") return *p = Precision::kFp32, true;
  if (s == "bf16") return *p = Precision::kBf16, true;
  return false;
}
const char* bf16_layers_name(Bf16Layers l) { return l == Bf16Layers::kAll ? "all" : "convs"; }
Bf16Layers auto_bf16_layers() { return Bf16Layers::kConvs; }
bool parse_bf16_layers(const std::string& s, Bf16Layers* l) {
  if (s == "convs") return *l = Bf16Layers::kConvs, true;
  if (s == "all") return *l = Bf16Layers::kAll, true;
  return false;
}

#if defined(RCAC_KERNELS_AVX512) && defined(RCAC_BF16_NATIVE_TU)
namespace bf16::native {  // conv3x3_bf16_native.cpp
void valid(float* out, const uint32_t* in, size_t chan_stride, const int* off, int pitch, int OH, int OW,
           const uint32_t* packed, const float* bias, int I2, int O, float* temp, int block_begin, int block_end,
           bool relu, const float* gate);
void wgrad(float* dK, const uint32_t* at2, int na, const uint16_t* B, int nb, int OH, int XP, size_t bplane, int W,
           const int* off);
void to_pairs(uint32_t* pairs, const float* src, int C, size_t plane, size_t stride);
void pad2_pairs(uint32_t* pairs, const float* src, int C, int H, int W);
void pair_transposed(float* at, int na, int OH, int OW);
void to_b16(uint16_t* d, const float* src, size_t n);
}  // namespace bf16::native
constexpr bool kNativeBuilt = true;
#else
constexpr bool kNativeBuilt = false;
#endif

namespace bf16 {

bool built() { return avx512::available(); }

bool cpu_has_native() {
#if defined(__x86_64__)
  unsigned a = 0, b = 0, c = 0, d = 0;
  if (!__builtin_cpu_supports("avx512f")) return false;
  if (!__get_cpuid_count(7, 1, &a, &b, &c, &d)) return false;
  return (a >> 5) & 1u;
#else
  return false;
#endif
}

std::string missing_isa() {
  // Asked once: cpuid is a VM exit under a hypervisor (microseconds), and the answer cannot change.
  static const std::string missing = []() -> std::string {
    if (!avx512::built()) return "AVX-512F (this build of rcac has no AVX-512 kernels)";
    if (!avx512::available()) return "AVX-512 F, BW, DQ and VL (this CPU, " + cpu_model_name() + ", lacks them)";
    if (!cpu_has_native()) return "AVX512-BF16 (this CPU lacks it)";
    if (!kNativeBuilt) return "AVX512-BF16 (this build's compiler has no AVX512-BF16: no native kernels were built)";
    return "";
  }();
  return missing;
}

namespace {
std::atomic<int> g_impl{-1};  // -1: not chosen yet
std::atomic<uint64_t> g_calls[3];  // product-kernel calls each implementation ran (kernel_calls)
inline void ran(Impl i) { g_calls[static_cast<int>(i)].fetch_add(1, std::memory_order_relaxed); }
}  // namespace

Impl default_impl() {
  static const Impl best = !missing_isa().empty() ? Impl::kEmulated : cpu_has_amx() ? Impl::kAmx : Impl::kNative;
  return best;
}

bool cpu_has_amx() {
#if defined(RCAC_BF16_AMX_TU)
  static const bool has = missing_isa().empty() && amx::available();
  return has;
#else
  return false;
#endif
}

void set_impl(Impl i) {
  if (i != Impl::kEmulated && !missing_isa().empty())
    throw std::runtime_error("bf16: the native kernels need " + missing_isa());
  if (i == Impl::kAmx && !cpu_has_amx()) throw std::runtime_error("bf16: this CPU (or kernel) gives no AMX-BF16");
  g_impl.store(static_cast<int>(i), std::memory_order_relaxed);
}
Impl impl() {
  const int v = g_impl.load(std::memory_order_relaxed);
  return v < 0 ? default_impl() : static_cast<Impl>(v);
}
uint64_t kernel_calls(Impl i) { return g_calls[static_cast<int>(i)].load(std::memory_order_relaxed); }
void count_kernel_call(Impl i) { ran(i); }

namespace {
std::atomic<int> g_variant{static_cast<int>(Variant::kDirect)};
}  // namespace
void set_variant(Variant v) { g_variant.store(static_cast<int>(v), std::memory_order_relaxed); }
Variant variant() { return static_cast<Variant>(g_variant.load(std::memory_order_relaxed)); }
const char* variant_name(Variant v) { return v == Variant::kWinograd ? "winograd" : "direct"; }
Variant auto_variant(Impl i) {
  (void)i;
  return Variant::kDirect;
}
bool parse_variant(const std::string& s, Variant* v) {
  if (s == "direct") return *v = Variant::kDirect, true;
  if (s == "winograd") return *v = Variant::kWinograd, true;
  return false;
}
const char* impl_name(Impl i) {
  return i == Impl::kAmx ? "amx" : i == Impl::kNative ? "avx512-bf16" : "emulated";
}

namespace {
inline int up_to(int n, int m) { return (n + m - 1) / m * m; }
inline int pairs_of(int c) { return (c + 1) / 2; }
}  // namespace

size_t packed_size(int O, int I) { return static_cast<size_t>(up_to(O, avx512::kOutBlock)) * pairs_of(I) * 9; }
size_t pairs_size(int C, size_t plane) { return static_cast<size_t>(pairs_of(C)) * plane; }
size_t padded_pairs_size(int C, int H, int W) { return pairs_size(C, static_cast<size_t>(H + 4) * (W + 4)); }
size_t wgrad_temp_size(int na, int OH, int OW) { return static_cast<size_t>(OH) * OW * up_to(na, 16); }
size_t b16_size(int nb, size_t bplane) { return (static_cast<size_t>(nb) * bplane + 4 + 1) / 2; }

void pack_kernel(float* packed, const float* w, int A, int B, bool transpose_flip) {
  const int O = transpose_flip ? B : A, I = transpose_flip ? A : B, I2 = pairs_of(I);
  constexpr int kOB = avx512::kOutBlock;
  std::fill(packed, packed + packed_size(O, I), 0.0f);
  for (int o = 0; o < O; ++o)
    for (int i = 0; i < I; ++i)
      for (int t = 0; t < 9; ++t) {
        const float v = avx512::kernel_tap(w, B, o, i, t, transpose_flip);
        float* word = packed + ((static_cast<size_t>(o / kOB) * I2 + i / 2) * 9 + t) * kOB + o % kOB;
        uint32_t u;
        std::memcpy(&u, word, sizeof u);
        u |= static_cast<uint32_t>(round_bits(v)) << ((i & 1) ? 16 : 0);
        std::memcpy(word, &u, sizeof u);
      }
}

#if defined(RCAC_KERNELS_AVX512)
RCAC_AVX512_BEGIN

namespace {
void valid_any(float* out, const uint32_t* in, size_t chan_stride, const int* off, int pitch, int OH, int OW,
               const uint32_t* packed, const float* bias, int I2, int O, float* temp, int block_begin, int block_end,
               bool relu, const float* gate) {
#if defined(RCAC_BF16_NATIVE_TU)
  if (impl() != Impl::kEmulated) {
    ran(Impl::kNative);
    return native::valid(out, in, chan_stride, off, pitch, OH, OW, packed, bias, I2, O, temp, block_begin, block_end,
                         relu, gate);
  }
#endif
  ran(Impl::kEmulated);
  valid_core<EmulatedDot>(out, in, chan_stride, off, pitch, OH, OW, packed, bias, I2, O, temp, block_begin, block_end,
                          relu, gate);
}

void wgrad_any(float* dK, const uint32_t* at2, int na, const uint16_t* B, int nb, int OH, int XP, size_t bplane,
               int W, const int* off) {
#if defined(RCAC_BF16_NATIVE_TU)
  if (impl() != Impl::kEmulated) {
    ran(Impl::kNative);
    return native::wgrad(dK, at2, na, B, nb, OH, XP, bplane, W, off);
  }
#endif
  ran(Impl::kEmulated);
  wgrad_core<EmulatedDot>(dK, at2, na, B, nb, OH, XP, bplane, W, off);
}

// A layout on the native conversions where the CPU runs the native kernels (the same bits: bf16_dot.h).
#if defined(RCAC_BF16_NATIVE_TU)
#define RCAC_LAYOUT(fn, ...) \
  (impl() != Impl::kEmulated ? native::fn(__VA_ARGS__) : fn##_core<EmulatedDot>(__VA_ARGS__))
#else
#define RCAC_LAYOUT(fn, ...) fn##_core<EmulatedDot>(__VA_ARGS__)
#endif

// A (na planes of OH×OW) as at2[y][xp][plane] pairs of positions (y, 2xp), (y, 2xp+1) — 0 past a row's end —
// built in place over A's transpose at[p][plane].
const uint32_t* transpose_pairs(float* scratch, const float* A, int na, int OH, int OW) {
  avx512::transpose_planes(scratch, A, na, static_cast<size_t>(OH) * OW);
  RCAC_LAYOUT(pair_transposed, scratch, na, OH, OW);
  return reinterpret_cast<const uint32_t*>(scratch);
}

// n floats as bf16 values, then 4 zeros (the weight gradient's last pair may read one past a plane's end).
const uint16_t* to_b16(float* dst, const float* src, size_t n) {
  auto* d = reinterpret_cast<uint16_t*>(dst);
  RCAC_LAYOUT(to_b16, d, src, n);
  return d;
}
}  // namespace

void to_pairs(float* pairs, const float* src, int C, size_t plane, size_t stride) {
  RCAC_LAYOUT(to_pairs, reinterpret_cast<uint32_t*>(pairs), src, C, plane, stride);
}

void pad2_pairs(float* pairs, const float* src, int C, int H, int W) {
  RCAC_LAYOUT(pad2_pairs, reinterpret_cast<uint32_t*>(pairs), src, C, H, W);
}
#undef RCAC_LAYOUT

// AMX is chosen only where conv3x3_amx.cpp was built (cpu_has_amx() is false otherwise).
// RCAC_RUN_AMX: the same for a product kernel, counted in kernel_calls.
#if defined(RCAC_BF16_AMX_TU)
#define RCAC_IF_AMX(call) \
  if (impl() == Impl::kAmx) return call
#define RCAC_RUN_AMX(call)      \
  if (impl() == Impl::kAmx) {   \
    ran(Impl::kAmx);            \
    return call;                \
  }
#else
#define RCAC_IF_AMX(call)
#define RCAC_RUN_AMX(call)
#endif

size_t valid_packed_size(int O, int I) {
  RCAC_IF_AMX(amx::packed_size(O, I));
  return packed_size(O, I);
}
void pack_valid(float* packed, const float* w, int A, int B, bool transpose_flip) {
  RCAC_IF_AMX(amx::pack_kernel(packed, w, A, B, transpose_flip));
  pack_kernel(packed, w, A, B, transpose_flip);
}
size_t valid_work_size(int I, int H, int W, int pad, int O) {
  RCAC_IF_AMX(amx::work_size(I, H, W, pad));
  const int Hp = H + 2 * pad, Wp = W + 2 * pad;
  return pairs_size(I, static_cast<size_t>(Hp) * Wp) + avx512::conv_temp_size(O, Hp, Wp) + 16;
}
void valid(float* out, const float* in, const float* packed, const float* bias, int I, int H, int W, int pad, int O,
           float* work, int block_begin, int block_end, bool relu, const float* gate) {
  RCAC_RUN_AMX(amx::conv3x3_valid(out, in, packed, bias, I, H, W, pad, O, work, block_begin, block_end, relu, gate));
  const int Hp = H + 2 * pad, Wp = W + 2 * pad;
  float* temp = work + pairs_size(I, static_cast<size_t>(Hp) * Wp);
  temp += (2 - (reinterpret_cast<uintptr_t>(temp) / sizeof(float)) % 2) % 2;  // the lane map's 8-byte entries
  if (pad == 0)
    to_pairs(work, in, I, static_cast<size_t>(H) * W, static_cast<size_t>(H) * W);
  else if (pad == 2)
    pad2_pairs(work, in, I, H, W);
  else
    throw std::invalid_argument("bf16::valid: pad must be 0 or 2");
  conv3x3_valid(out, work, packed, bias, I, Hp, Wp, O, temp, block_begin, block_end, relu, gate);
}

size_t s2_work_size(int I, int H, int W, int O) {
  RCAC_IF_AMX(amx::s2_work_size(I, H, W));
  return pairs_size(I, avx512::phases_size(1, H, W)) + avx512::conv_s2_temp_size(O, H, W) + 16;
}
void s2(float* out, const float* phases, const float* packed, const float* bias, int I, int H, int W, int O,
        float* work, int block_begin, int block_end, bool relu) {
  RCAC_RUN_AMX(amx::conv3x3_s2(out, phases, packed, bias, I, H, W, O, work, block_begin, block_end, relu));
  const size_t block = avx512::phases_size(1, H, W);  // one channel's 4 phase planes
  float* temp = work + pairs_size(I, block);
  temp += (2 - (reinterpret_cast<uintptr_t>(temp) / sizeof(float)) % 2) % 2;
  to_pairs(work, phases, I, block, block);
  conv3x3_s2(out, work, packed, bias, I, H, W, O, temp, block_begin, block_end, relu);
}
size_t wgrad_work_size(int na, int nb, int OH, int OW) {
  RCAC_IF_AMX(amx::wgrad_work_size(na, nb, OH, OW, OW + 2, 2 * (OW + 2) + 2, 1));
  return wgrad_temp_size(na, OH, OW) + b16_size(nb, static_cast<size_t>(OH + 2) * (OW + 2));
}
void wgrad(float* dK, const float* A, const float* B, int na, int nb, int OH, int OW, float* work) {
  RCAC_RUN_AMX(amx::corr3x3_wgrad(dK, A, B, na, nb, OH, OW, work));
  corr3x3_wgrad(dK, A, B, na, nb, OH, OW, work, work + wgrad_temp_size(na, OH, OW));
}
size_t s2_wgrad_work_size(int na, int nb, int H, int W) {
  const int OH = (H - 3) / 2 + 1, OW = (W - 3) / 2 + 1, PW = (W + 1) / 2;
  RCAC_IF_AMX(amx::wgrad_work_size(na, nb, OH, OW, PW, PW + 1, 4));
  return wgrad_temp_size(na, OH, OW) + b16_size(nb, avx512::phases_size(1, H, W));
}
void s2_wgrad(float* dK, const float* A, const float* phases, int na, int nb, int H, int W, float* work) {
  RCAC_RUN_AMX(amx::corr3x3_s2_wgrad(dK, A, phases, na, nb, H, W, work));
  const int OH = (H - 3) / 2 + 1, OW = (W - 3) / 2 + 1;
  corr3x3_s2_wgrad(dK, A, phases, na, nb, H, W, work, work + wgrad_temp_size(na, OH, OW));
}

void conv3x3_valid(float* out, const float* pairs, const float* packed, const float* bias, int I, int H, int W, int O,
                   float* temp, int block_begin, int block_end, bool relu, const float* gate) {
  int off[9];
  for (int t = 0; t < 9; ++t) off[t] = (t / 3) * W + t % 3;
  valid_any(out, reinterpret_cast<const uint32_t*>(pairs), static_cast<size_t>(H) * W, off, W, H - 2, W - 2,
            reinterpret_cast<const uint32_t*>(packed), bias, pairs_of(I), O, temp, block_begin, block_end, relu, gate);
}

void conv3x3_s2(float* out, const float* pairs, const float* packed, const float* bias, int I, int H, int W, int O,
                float* temp, int block_begin, int block_end, bool relu) {
  const int PH = (H + 1) / 2, PW = (W + 1) / 2;
  int off[9];
  avx512::phase_offsets(off, PH, PW);
  valid_any(out, reinterpret_cast<const uint32_t*>(pairs), static_cast<size_t>(4) * PH * PW, off, PW,
            (H - 3) / 2 + 1, (W - 3) / 2 + 1, reinterpret_cast<const uint32_t*>(packed), bias, pairs_of(I), O, temp,
            block_begin, block_end, relu, nullptr);
}

void corr3x3_wgrad(float* dK, const float* A, const float* B, int na, int nb, int OH, int OW, float* scratch,
                   float* b16) {
  const int W = OW + 2;
  const size_t bplane = static_cast<size_t>(OH + 2) * W;
  int off[9];
  for (int t = 0; t < 9; ++t) off[t] = (t / 3) * W + t % 3;
  const uint32_t* at2 = transpose_pairs(scratch, A, na, OH, OW);
  wgrad_any(dK, at2, na, to_b16(b16, B, nb * bplane), nb, OH, (OW + 1) / 2, bplane, W, off);
}

void corr3x3_s2_wgrad(float* dK, const float* A, const float* phases, int na, int nb, int H, int W, float* scratch,
                      float* b16) {
  const int PH = (H + 1) / 2, PW = (W + 1) / 2, OH = (H - 3) / 2 + 1, OW = (W - 3) / 2 + 1;
  const size_t bplane = static_cast<size_t>(4) * PH * PW;
  int off[9];
  avx512::phase_offsets(off, PH, PW);
  const uint32_t* at2 = transpose_pairs(scratch, A, na, OH, OW);
  wgrad_any(dK, at2, na, to_b16(b16, phases, nb * bplane), nb, OH, (OW + 1) / 2, bplane, PW, off);
}

RCAC_REGION_END
#else

size_t valid_packed_size(int, int) { throw std::logic_error("bf16: built without AVX-512"); }
void pack_valid(float*, const float*, int, int, bool) { throw std::logic_error("bf16: built without AVX-512"); }
size_t valid_work_size(int, int, int, int, int) { throw std::logic_error("bf16: built without AVX-512"); }
size_t s2_work_size(int, int, int, int) { throw std::logic_error("bf16: built without AVX-512"); }
void s2(float*, const float*, const float*, const float*, int, int, int, int, float*, int, int, bool) {
  throw std::logic_error("bf16: built without AVX-512");
}
size_t wgrad_work_size(int, int, int, int) { throw std::logic_error("bf16: built without AVX-512"); }
void wgrad(float*, const float*, const float*, int, int, int, int, float*) {
  throw std::logic_error("bf16: built without AVX-512");
}
size_t s2_wgrad_work_size(int, int, int, int) { throw std::logic_error("bf16: built without AVX-512"); }
void s2_wgrad(float*, const float*, const float*, int, int, int, int, float*) {
  throw std::logic_error("bf16: built without AVX-512");
}
void valid(float*, const float*, const float*, const float*, int, int, int, int, int, float*, int, int, bool,
           const float*) {
  throw std::logic_error("bf16: built without AVX-512");
}
void to_pairs(float*, const float*, int, size_t, size_t) { throw std::logic_error("bf16: built without AVX-512"); }
void pad2_pairs(float*, const float*, int, int, int) { throw std::logic_error("bf16: built without AVX-512"); }
void conv3x3_valid(float*, const float*, const float*, const float*, int, int, int, int, float*, int, int, bool,
                   const float*) {
  throw std::logic_error("bf16: built without AVX-512");
}
void conv3x3_s2(float*, const float*, const float*, const float*, int, int, int, int, float*, int, int, bool) {
  throw std::logic_error("bf16: built without AVX-512");
}
void corr3x3_wgrad(float*, const float*, const float*, int, int, int, int, float*, float*) {
  throw std::logic_error("bf16: built without AVX-512");
}
void corr3x3_s2_wgrad(float*, const float*, const float*, int, int, int, int, float*, float*) {
  throw std::logic_error("bf16: built without AVX-512");
}

#endif

}  // namespace bf16
}  // namespace rcac::nn
