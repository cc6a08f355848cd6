// conv3x3_amx.cpp — the AMX kernel of conv3x3_amx.h. Built with -mamx-tile -mamx-bf16 where the compiler has them;
// every entry but available() executes tile instructions, so nothing here may run before available() said yes.
// One call: input → channels-last bf16 (zero rows past the grid), then per block of 32 output channels and 32
// positions of the virtual grid four C tiles (2 position halves × 2 channel halves) accumulate 9 taps × ceil(I/32)
// K-chunks, each step two A loads (16 positions × 32 channels) and two B loads (32 channels × 16 outputs). The
// tiles are stored to a 32×32 block, transposed through registers and compress-stored as the fp32 kernels do.
#include "common/nn/conv3x3_amx.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <stdexcept>

#include "common/nn/bf16.h"

#include "common/nn/conv3x3_avx512.h"
#include "common/nn/conv3x3_bf16_kernels.h"
#include "common/nn/conv3x3_lanes.h"

#if defined(__x86_64__)
#include <cpuid.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

namespace rcac::nn::bf16::amx {

namespace {
constexpr int kTileBytes = 1024;  // 16 rows × 64 bytes
inline int up(int n, int m) { return (n + m - 1) / m * m; }
}  // namespace

bool available() {
#if defined(__x86_64__) && defined(__AMX_BF16__) && defined(__AMX_TILE__)
  static const bool ok = [] {
    unsigned a = 0, b = 0, c = 0, d = 0;
    if (!__get_cpuid_count(7, 0, &a, &b, &c, &d)) return false;
    if (!((d >> 22) & 1u) || !((d >> 24) & 1u)) return false;  // AMX-BF16, AMX-TILE
    constexpr long kReqXcompPerm = 0x1023, kXfeatureXtiledata = 18;
    return syscall(SYS_arch_prctl, kReqXcompPerm, kXfeatureXtiledata) == 0;
  }();
  return ok;
#else
  return false;
#endif
}

size_t packed_size(int O, int I) {
  return static_cast<size_t>(up(O, 32) / 32) * 9 * (up(I, 32) / 32) * 2 * kTileBytes / sizeof(float);
}

void pack_kernel(float* packed, const float* w, int A, int B, bool transpose_flip) {
  const int O = transpose_flip ? B : A, I = transpose_flip ? A : B, KC = up(I, 32) / 32;
  auto* p = reinterpret_cast<uint16_t*>(packed);
  std::memset(packed, 0, packed_size(O, I) * sizeof(float));
  for (int o = 0; o < O; ++o)
    for (int i = 0; i < I; ++i)
      for (int t = 0; t < 9; ++t) {
        const float v = transpose_flip ? w[(static_cast<size_t>(i) * B + o) * 9 + (8 - t)]
                                       : w[(static_cast<size_t>(o) * B + i) * 9 + t];
        const size_t tile = ((static_cast<size_t>(o / 32) * 9 + t) * KC + i / 32) * 2 + (o % 32) / 16;
        // B tile: row = input-channel pair, column = output channel, two bf16 per column (channels 2r, 2r+1).
        p[tile * (kTileBytes / 2) + ((i % 32) / 2) * 32 + (o % 16) * 2 + (i % 2)] = round_bits(v);
      }
}

namespace {
struct Layout {
  int Hp, Wp, OH, OW, NV, NV32, rows, Ipad;
  Layout(int I, int H, int W, int pad)
      : Hp(H + 2 * pad), Wp(W + 2 * pad), OH(Hp - 2), OW(Wp - 2), NV((OH - 1) * Wp + OW), NV32(up(NV, 32)),
        rows(NV32 + 2 * Wp + 2), Ipad(up(I, 32)) {}
  // Floats of each part: lane map, the 32×32 C block, the bf16 channels-last input.
  size_t lanes() const { return static_cast<size_t>(NV32 / 16) * 2; }
  size_t cblock() const { return 32 * 32 + 16; }
  size_t hwc() const { return static_cast<size_t>(rows) * Ipad / 2; }
};
}  // namespace

size_t work_size(int I, int H, int W, int pad) {
  const Layout L(I, H, W, pad);
  return L.lanes() + L.cblock() + L.hwc() + 64;
}

#if defined(__AVX512F__) && defined(__AMX_BF16__) && defined(__AMX_TILE__)

namespace {
struct alignas(64) TileConfig {
  uint8_t palette = 1, start_row = 0, reserved[14] = {};
  uint16_t colsb[16] = {};
  uint8_t rows[16] = {};
};

// in (I float planes H×W) as channels-last bf16 rows of Ipad channels on the padded grid; rows past it are zero.
// 16 channels × 16 positions at a time through registers (transpose, round, narrow), written where each position
// lands on the padded grid.
void to_hwc(uint16_t* hwc, const float* in, int I, int H, int W, int pad, const Layout& L) {
  std::memset(hwc, 0, static_cast<size_t>(L.rows) * L.Ipad * sizeof(uint16_t));
  const size_t P = static_cast<size_t>(H) * W;
  for (size_t p0 = 0; p0 < P; p0 += 16) {
    const int np = static_cast<int>(std::min<size_t>(16, P - p0));
    const __mmask16 m = avx512::tail_mask(np);
    size_t row[16];
    for (int k = 0; k < np; ++k) {
      const size_t p = p0 + k;
      row[k] = (static_cast<size_t>(p / W + pad) * L.Wp + p % W + pad) * L.Ipad;
    }
    for (int c0 = 0; c0 < I; c0 += 16) {
      __m512 r[16];
#pragma GCC unroll 16
      for (int k = 0; k < 16; ++k)
        r[k] = c0 + k < I ? _mm512_maskz_loadu_ps(m, in + static_cast<size_t>(c0 + k) * P + p0) : _mm512_setzero_ps();
      avx512::transpose16(r);  // r[k]: position p0 + k, lanes = channels c0…c0+15
      for (int k = 0; k < np; ++k)
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(hwc + row[k] + c0),
                            _mm512_cvtepi32_epi16(_mm512_srli_epi32(round_hi(r[k]), 16)));
    }
  }
}
}  // namespace

void conv3x3_valid(float* out, const float* in, const float* packed, const float* bias, int I, int H, int W, int pad,
                   int O, float* work, int block_begin, int block_end, bool relu, const float* gate) {
  const Layout L(I, H, W, pad);
  const int KC = L.Ipad / 32, rowb = L.Ipad * 2;  // K-chunks of 32 channels; bytes per input row
  auto* lanes = reinterpret_cast<avx512::LaneMap*>(work);
  float* cblk = work + L.lanes();
  cblk += (16 - (reinterpret_cast<uintptr_t>(cblk) / sizeof(float)) % 16) % 16;  // 64-byte aligned
  auto* hwc = reinterpret_cast<uint16_t*>(cblk + 32 * 32);
  avx512::build_lane_map(lanes, L.NV, L.NV32, L.Wp, L.OW);
  to_hwc(hwc, in, I, H, W, pad, L);
  int off[9];
  for (int t = 0; t < 9; ++t) off[t] = (t / 3) * L.Wp + t % 3;
  const int c_lo = block_begin * avx512::kOutBlock;
  const int c_hi = block_end < 0 ? O : std::min(O, block_end * avx512::kOutBlock);
  const size_t out_plane = static_cast<size_t>(L.OH) * L.OW;
  const auto* wp = reinterpret_cast<const char*>(packed);
  const auto* xb = reinterpret_cast<const char*>(hwc);

  TileConfig cfg;
  for (int i = 0; i < 8; ++i) cfg.colsb[i] = 64, cfg.rows[i] = 16;
  _tile_loadconfig(&cfg);
  for (int ob = c_lo / 32; ob * 32 < c_hi; ++ob) {
    for (int p0 = 0; p0 < L.NV; p0 += 32) {
      _tile_zero(0);
      _tile_zero(1);
      _tile_zero(2);
      _tile_zero(3);
      for (int t = 0; t < 9; ++t)
        for (int kc = 0; kc < KC; ++kc) {
          const char* a = xb + static_cast<size_t>(p0 + off[t]) * rowb + kc * 64;
          const char* b = wp + (((static_cast<size_t>(ob) * 9 + t) * KC + kc) * 2) * kTileBytes;
          _tile_loadd(4, a, rowb);
          _tile_loadd(5, a + 16 * static_cast<size_t>(rowb), rowb);
          _tile_loadd(6, b, 64);
          _tile_loadd(7, b + kTileBytes, 64);
          _tile_dpbf16ps(0, 4, 6);  // positions 0–15 × channels 0–15
          _tile_dpbf16ps(1, 4, 7);  // positions 0–15 × channels 16–31
          _tile_dpbf16ps(2, 5, 6);
          _tile_dpbf16ps(3, 5, 7);
        }
      _tile_stored(0, cblk, 128);
      _tile_stored(1, cblk + 16, 128);
      _tile_stored(2, cblk + 16 * 32, 128);
      _tile_stored(3, cblk + 16 * 32 + 16, 128);
      for (int k = 0; k < 2; ++k) {  // 16 positions each
        const avx512::LaneMap lm = lanes[p0 / 16 + k];
        if (!lm.valid) continue;
        for (int g = 0; g < 2; ++g) {  // 16 output channels each
          __m512 r[16];
#pragma GCC unroll 16
          for (int m = 0; m < 16; ++m) r[m] = _mm512_load_ps(cblk + (16 * k + m) * 32 + 16 * g);
          avx512::transpose16(r);  // r[j]: output channel j, lanes = positions
          for (int j = 0; j < 16; ++j) {
            const int o = ob * 32 + 16 * g + j;
            if (o < c_lo || o >= c_hi) continue;
            const size_t at = static_cast<size_t>(o) * out_plane;
            avx512::store_vector(out + at, r[j], lm, bias ? bias[o] : 0.0f, relu, gate ? gate + at : nullptr);
          }
        }
      }
    }
  }
  _tile_release();
}

#else

void conv3x3_valid(float*, const float*, const float*, const float*, int, int, int, int, int, float*, int, int, bool,
                   const float*) {
  throw std::logic_error("bf16::amx: built without AMX");
}

#endif

}  // namespace rcac::nn::bf16::amx
