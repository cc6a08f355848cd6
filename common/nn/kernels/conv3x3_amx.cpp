// conv3x3_amx.cpp — the AMX kernel of conv3x3_amx.h. Built with -mamx-tile -mamx-bf16 where the compiler has them;
// every entry but available() executes tile instructions, so nothing here may run before available() said yes.
// One call: input → channels-last bf16 (zero rows past the grid), then per block of 32 output channels and 32
// positions of the virtual grid four C tiles (2 position halves × 2 channel halves) accumulate 9 taps × ceil(I/32)
// K-chunks, each step two A loads (16 positions × 32 channels) and two B loads (32 channels × 16 outputs). The
// tiles are stored to a 32×32 block, transposed through registers and compress-stored as the fp32 kernels do.
#include "common/nn/kernels/conv3x3_amx.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <stdexcept>

#include "common/nn/bf16.h"

#include "common/nn/kernels/conv3x3_avx512.h"
#include "common/nn/kernels/conv3x3_bf16_kernels.h"
#include "common/nn/kernels/conv3x3_lanes.h"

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
#if defined(RCAC_KERNELS_AVX512) && defined(RCAC_BF16_AMX_TU)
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

// The forward's K-chunks: one of ceil(I/2) channel pairs where I ≤ 32 (the first layer's 9 channels are 5 pair
// rows, not 16), else chunks of 16 pairs with the last one zero-padded.
inline int chunk_pairs(int I) { return I <= 32 ? (I + 1) / 2 : 16; }
inline int chunks(int I) { return I <= 32 ? 1 : up(I, 32) / 32; }

size_t packed_size(int O, int I) {
  // [ceil(O/32)][9][chunks][2 halves of 16 outputs][16][2·chunk_pairs] bf16
  return static_cast<size_t>(up(O, 32) / 32) * 9 * chunks(I) * 2 * 16 * 2 * chunk_pairs(I) / 2;
}

void pack_kernel(float* packed, const float* w, int A, int B, bool transpose_flip) {
  const int O = transpose_flip ? B : A, I = transpose_flip ? A : B, KC = chunks(I), K = 2 * chunk_pairs(I);
  auto* p = reinterpret_cast<uint16_t*>(packed);
  std::memset(packed, 0, packed_size(O, I) * sizeof(float));
  for (int o = 0; o < O; ++o)
    for (int i = 0; i < I; ++i)
      for (int t = 0; t < 9; ++t) {
        const float v = avx512::kernel_tap(w, B, o, i, t, transpose_flip);
        // A tile: row = output channel, column = input channel within the chunk (pairs in channel order).
        const size_t tile = ((static_cast<size_t>(o / 32) * 9 + t) * KC + i / 32) * 2 + (o % 32) / 16;
        p[(tile * 16 + o % 16) * K + i % 32] = round_bits(v);
      }
}

namespace {
// Channels-last bf16 rows: `rows` positions of `cpad` channels (a multiple of 32), 64-byte K-chunks.
inline size_t hwc_floats(size_t rows, int cpad) { return (rows * cpad + 1) / 2; }
// Positions of the virtual grid (outputs on the input's row pitch) and the rows a tile may read past them.
struct Grid {
  int OH, OW, pitch, NV, NV32;
  Grid(int oh, int ow, int p) : OH(oh), OW(ow), pitch(p), NV((oh - 1) * p + ow), NV32(up(NV, 32)) {}
  size_t rows(int max_off) const { return static_cast<size_t>(NV32) + max_off + 2; }
};
}  // namespace

// The forward's input: chunks·16 planes of channel pairs (zero past I), each plane `stride` words so that a tile
// may read 32 positions past any output position plus the largest tap offset.
inline size_t pair_planes(int I) { return static_cast<size_t>(chunks(I)) * chunk_pairs(I); }

size_t work_size(int I, int H, int W, int pad) {
  const int Hp = H + 2 * pad, Wp = W + 2 * pad;
  const Grid g(Hp - 2, Wp - 2, Wp);
  return static_cast<size_t>(g.NV32 / 16) * 2 + 16 * 16 + 16 + pair_planes(I) * g.rows(2 * Wp + 2) + 64;
}
size_t s2_work_size(int I, int H, int W) {
  const int PW = (W + 1) / 2;
  const Grid g((H - 3) / 2 + 1, (W - 3) / 2 + 1, PW);
  return static_cast<size_t>(g.NV32 / 16) * 2 + 16 * 16 + 16 + 4 * pair_planes(I) * g.rows(PW + 1) + 64;
}
size_t wgrad_work_size(int na, int nb, int OH, int OW, int pitch, int max_off, int groups) {
  groups = std::max(groups, 1);
  const Grid g(OH, OW, pitch);
  const size_t a = static_cast<size_t>(up(na, 16)) * g.NV32 / 2;                  // A on the virtual grid, bf16
  const size_t hwc = hwc_floats(g.rows(max_off) + 1, up(nb, 32));                 // one group's B, channels-last
  const size_t pairs = static_cast<size_t>(g.rows(max_off)) * up(nb, 32);         // one group's position pairs
  return a + hwc + groups * pairs + 16 * 16 + 64;
}

#if defined(RCAC_KERNELS_AVX512) && defined(RCAC_BF16_AMX_TU)
RCAC_AVX512_BEGIN
RCAC_AMX_BEGIN

namespace {
struct alignas(64) TileConfig {
  uint8_t palette = 1, start_row = 0, reserved[14] = {};
  uint16_t colsb[16] = {};
  uint8_t rows[16] = {};
};
// All eight tiles 16 rows × 64 bytes: C (fp32 16×16), A (16 × 32 bf16), B (16 pairs × 16 × 2 bf16).
struct Tiles {
  Tiles() {
    TileConfig cfg;
    for (int i = 0; i < 8; ++i) cfg.colsb[i] = 64, cfg.rows[i] = 16;
    _tile_loadconfig(&cfg);
  }
  ~Tiles() { _tile_release(); }
};

inline float* align64(float* p) { return p + (16 - (reinterpret_cast<uintptr_t>(p) / sizeof(float)) % 16) % 16; }

// C channels (planes H×W, `cstride` floats apart) as channels-last bf16 rows of cpad channels at row
// (y + pad)·Wp + x + pad; `rows` rows in all, every other entry zero. Row by row, 16 channels × 16 positions at
// a time through registers (transpose, round, narrow); only what no position writes is zeroed first.
void to_hwc(uint16_t* hwc, size_t rows, int cpad, const float* in, int C, size_t cstride, int H, int W, int pad,
            int Wp) {
  const size_t first = (static_cast<size_t>(pad) * Wp + pad), last = (static_cast<size_t>(H - 1 + pad) * Wp + W + pad);
  std::memset(hwc, 0, first * cpad * sizeof(uint16_t));  // the rows above and the left border of the first row
  std::memset(hwc + last * cpad, 0, (rows - last) * cpad * sizeof(uint16_t));  // below
  const int c16 = (C + 15) / 16 * 16;
  for (int y = 0; y < H; ++y) {
    uint16_t* row = hwc + (static_cast<size_t>(y + pad) * Wp + pad) * cpad;
    if (pad > 0 && y + 1 < H) std::memset(row + static_cast<size_t>(W) * cpad, 0, 2 * pad * cpad * sizeof(uint16_t));
    const float* src = in + static_cast<size_t>(y) * W;
    for (int x0 = 0; x0 < W; x0 += 16) {
      const int nx = std::min(16, W - x0);
      const __mmask16 m = avx512::tail_mask(nx);
      for (int c0 = 0; c0 < C; c0 += 16) {
        __m512 r[16];
#pragma GCC unroll 16
        for (int k = 0; k < 16; ++k)
          r[k] = c0 + k < C ? _mm512_maskz_loadu_ps(m, src + (c0 + k) * cstride + x0) : _mm512_setzero_ps();
        avx512::transpose16(r);  // r[k]: position x0 + k, lanes = channels c0…c0+15
        for (int k = 0; k < nx; ++k)
          _mm256_storeu_si256(reinterpret_cast<__m256i*>(row + static_cast<size_t>(x0 + k) * cpad + c0),
                              _mm512_cvtepi32_epi16(_mm512_srli_epi32(round_hi(r[k]), 16)));
      }
      for (int c0 = c16; c0 < cpad; c0 += 16)  // channels past C
        for (int k = 0; k < nx; ++k)
          _mm256_storeu_si256(reinterpret_cast<__m256i*>(row + static_cast<size_t>(x0 + k) * cpad + c0),
                              _mm256_setzero_si256());
    }
  }
}

// C planes (H×W, `cstride` floats apart) as pair planes of `stride` words: word (y + pad)·Wp + x + pad of plane c2
// holds channels 2c2 (low half) and 2c2 + 1 (high half); `planes` planes in all, every other word zero.
void to_pair_planes(uint32_t* dst, size_t planes, size_t stride, const float* in, int C, size_t cstride, int H,
                    int W, int pad, int Wp) {
  std::memset(dst, 0, planes * stride * sizeof(uint32_t));
  for (int c2 = 0; 2 * c2 < C; ++c2) {
    const float* lo = in + 2 * c2 * cstride;
    const float* hi = 2 * c2 + 1 < C ? lo + cstride : nullptr;
    uint32_t* d = dst + c2 * stride + static_cast<size_t>(pad) * Wp + pad;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; x += 16) {
        const __mmask16 m = avx512::tail_mask(W - x);
        const size_t at = static_cast<size_t>(y) * W + x;
        const __m512 a = _mm512_maskz_loadu_ps(m, lo + at);
        const __m512 b = hi ? _mm512_maskz_loadu_ps(m, hi + at) : _mm512_setzero_ps();
        _mm512_mask_storeu_epi32(d + static_cast<size_t>(y) * Wp + x, m,
                                 _mm512_or_si512(_mm512_srli_epi32(round_hi(a), 16), round_hi(b)));
      }
  }
}

// The forward core, C = W·X: per block of 32 output channels × 32 positions of the virtual grid, four C tiles
// (2 halves of 16 outputs × 2 runs of 16 positions) accumulate, for each tap t and K-chunk, A = the packed weights
// (16 outputs × K) and B = 16 positions of the pair planes of group[t] at position p + off[t] (K/2 pair rows).
// A C tile's row is one output channel's 16 positions: stored as it is, no transpose.
void valid_core(float* out, const uint32_t* const* planes, size_t stride, const int* group, const int* off, int I,
                const Grid& g, const float* packed, const float* bias, float* cblk, const avx512::LaneMap* lanes,
                int c_lo, int c_hi, bool relu, const float* gate) {
  const int KC = chunks(I), KP = chunk_pairs(I), arow = 4 * KP;  // bytes per A row: 2·KP bf16
  TileConfig cfg;
  for (int i = 0; i < 4; ++i) cfg.colsb[i] = 64, cfg.rows[i] = 16;  // C: 16 × 16 fp32
  for (int i = 4; i < 6; ++i) cfg.colsb[i] = static_cast<uint16_t>(arow), cfg.rows[i] = 16;  // A: 16 × 2·KP bf16
  for (int i = 6; i < 8; ++i) cfg.colsb[i] = 64, cfg.rows[i] = static_cast<uint8_t>(KP);  // B: KP pairs × 16
  _tile_loadconfig(&cfg);
  const size_t out_plane = static_cast<size_t>(g.OH) * g.OW;
  const auto* wp = reinterpret_cast<const char*>(packed);
  const size_t a_tile = static_cast<size_t>(16) * arow, bstride = stride * sizeof(uint32_t);
  for (int ob = c_lo / 32; ob * 32 < c_hi; ++ob) {
    for (int p0 = 0; p0 < g.NV; p0 += 32) {
      _tile_zero(0);
      _tile_zero(1);
      _tile_zero(2);
      _tile_zero(3);
      for (int t = 0; t < 9; ++t)
        for (int kc = 0; kc < KC; ++kc) {
          const char* a = wp + ((static_cast<size_t>(ob) * 9 + t) * KC + kc) * 2 * a_tile;
          const auto* b = reinterpret_cast<const char*>(planes[group[t]] + kc * 16 * stride + p0 + off[t]);
          _tile_loadd(4, a, arow);
          _tile_loadd(5, a + a_tile, arow);
          _tile_loadd(6, b, bstride);
          _tile_loadd(7, b + 64, bstride);
          _tile_dpbf16ps(0, 4, 6);  // outputs 0–15 × positions 0–15
          _tile_dpbf16ps(1, 4, 7);  // outputs 0–15 × positions 16–31
          _tile_dpbf16ps(2, 5, 6);  // outputs 16–31 × positions 0–15
          _tile_dpbf16ps(3, 5, 7);
        }
      for (int c = 0; c < 4; ++c) {
        const int oh = c >> 1, k = c & 1;
        const avx512::LaneMap lm = lanes[p0 / 16 + k];
        if (!lm.valid) continue;
        switch (c) {  // tile numbers must be constants
          case 0: _tile_stored(0, cblk, 64); break;
          case 1: _tile_stored(1, cblk, 64); break;
          case 2: _tile_stored(2, cblk, 64); break;
          default: _tile_stored(3, cblk, 64); break;
        }
        for (int j = 0; j < 16; ++j) {
          const int o = ob * 32 + oh * 16 + j;
          if (o < c_lo || o >= c_hi) continue;
          const size_t at = static_cast<size_t>(o) * out_plane;
          avx512::store_vector(out + at, _mm512_load_ps(cblk + 16 * j), lm, bias ? bias[o] : 0.0f, relu,
                               gate ? gate + at : nullptr);
        }
      }
    }
  }
  _tile_release();
}
}  // namespace

void conv3x3_valid(float* out, const float* in, const float* packed, const float* bias, int I, int H, int W, int pad,
                   int O, float* work, int block_begin, int block_end, bool relu, const float* gate) {
  const int Hp = H + 2 * pad, Wp = W + 2 * pad;
  const Grid g(Hp - 2, Wp - 2, Wp);
  auto* lanes = reinterpret_cast<avx512::LaneMap*>(work);
  float* cblk = align64(work + static_cast<size_t>(g.NV32 / 16) * 2);
  auto* pairs = reinterpret_cast<uint32_t*>(cblk + 16 * 16);
  const size_t stride = g.rows(2 * Wp + 2);
  avx512::build_lane_map(lanes, g.NV, g.NV32, g.pitch, g.OW);
  to_pair_planes(pairs, pair_planes(I), stride, in, I, static_cast<size_t>(H) * W, H, W, pad, Wp);
  int off[9], group[9] = {};
  for (int t = 0; t < 9; ++t) off[t] = (t / 3) * Wp + t % 3;
  const uint32_t* groups[1] = {pairs};
  const int c_lo = block_begin * avx512::kOutBlock;
  const int c_hi = block_end < 0 ? O : std::min(O, block_end * avx512::kOutBlock);
  valid_core(out, groups, stride, group, off, I, g, packed, bias, cblk, lanes, c_lo, c_hi, relu, gate);
}

void conv3x3_s2(float* out, const float* phases, const float* packed, const float* bias, int I, int H, int W, int O,
                float* work, int block_begin, int block_end, bool relu) {
  const int PH = (H + 1) / 2, PW = (W + 1) / 2;
  const Grid g((H - 3) / 2 + 1, (W - 3) / 2 + 1, PW);
  auto* lanes = reinterpret_cast<avx512::LaneMap*>(work);
  float* cblk = align64(work + static_cast<size_t>(g.NV32 / 16) * 2);
  const size_t stride = g.rows(PW + 1), plane = static_cast<size_t>(PH) * PW;
  const uint32_t* groups[4];
  auto* next = reinterpret_cast<uint32_t*>(cblk + 16 * 16);
  for (int ph = 0; ph < 4; ++ph) {  // phase (row parity, column parity) of every channel, as pair planes
    to_pair_planes(next, pair_planes(I), stride, phases + ph * plane, I, 4 * plane, PH, PW, 0, PW);
    groups[ph] = next;
    next += pair_planes(I) * stride;
  }
  avx512::build_lane_map(lanes, g.NV, g.NV32, g.pitch, g.OW);
  int off[9], group[9];
  for (int t = 0; t < 9; ++t) {
    const int ky = t / 3, kx = t % 3;
    group[t] = (ky & 1) * 2 + (kx & 1), off[t] = (ky >> 1) * PW + (kx >> 1);
  }
  const int c_lo = block_begin * avx512::kOutBlock;
  const int c_hi = block_end < 0 ? O : std::min(O, block_end * avx512::kOutBlock);
  valid_core(out, groups, stride, group, off, I, g, packed, bias, cblk, lanes, c_lo, c_hi, relu, nullptr);
}

namespace {
// dK[a][b][t] += Σ_q A_v[a][q] · B_{group[t]}[b][q + off[t]] over the virtual grid q (A is zero in its spare
// columns). A tiles: 16 planes × 32 positions of A_v; B tiles: 16 position pairs × 16 planes × 2 from the pair
// array (B at q and q + 1 for every q), so a tap's odd offset needs no second layout.
void wgrad_core(float* dK, const uint16_t* av, int a_row, int na, const uint16_t* const* pairs, int pair_row,
                const int* group, const int* off, int nb, const Grid& g, float* ctmp) {
  Tiles tiles;
  for (int a0 = 0; a0 < na; a0 += 32)
    for (int b0 = 0; b0 < nb; b0 += 32)
      for (int t = 0; t < 9; ++t) {
        _tile_zero(0);
        _tile_zero(1);
        _tile_zero(2);
        _tile_zero(3);
        const char* pb = reinterpret_cast<const char*>(pairs[group[t]]) + b0 * 4;
        for (int q0 = 0; q0 < g.NV; q0 += 32) {
          const char* a = reinterpret_cast<const char*>(av + static_cast<size_t>(a0) * a_row + q0);
          const char* b = pb + static_cast<size_t>(q0 + off[t]) * pair_row;
          _tile_loadd(4, a, a_row * 2);
          _tile_loadd(5, a + 16 * static_cast<size_t>(a_row) * 2, a_row * 2);
          _tile_loadd(6, b, 2 * pair_row);
          _tile_loadd(7, b + 64, 2 * pair_row);
          _tile_dpbf16ps(0, 4, 6);  // planes a0…a0+15 × b0…b0+15
          _tile_dpbf16ps(1, 4, 7);
          _tile_dpbf16ps(2, 5, 6);
          _tile_dpbf16ps(3, 5, 7);
        }
        for (int c = 0; c < 4; ++c) {
          switch (c) {  // tile numbers must be constants
            case 0: _tile_stored(0, ctmp, 64); break;
            case 1: _tile_stored(1, ctmp, 64); break;
            case 2: _tile_stored(2, ctmp, 64); break;
            default: _tile_stored(3, ctmp, 64); break;
          }
          const int ar = a0 + (c >> 1) * 16, br = b0 + (c & 1) * 16;
          for (int i = 0; i < 16 && ar + i < na; ++i)
            for (int j = 0; j < 16 && br + j < nb; ++j)
              dK[(static_cast<size_t>(ar + i) * nb + br + j) * 9 + t] += ctmp[i * 16 + j];
        }
      }
}

// The pair array of one channels-last B (rows + 1 rows): row q < rows holds, for every channel c, (B[c][q],
// B[c][q+1]).
void to_pairs(uint16_t* pairs, const uint16_t* hwc, size_t rows, int cpad) {
  const __m512i lo = _mm512_set_epi16(47, 15, 46, 14, 45, 13, 44, 12, 43, 11, 42, 10, 41, 9, 40, 8, 39, 7, 38, 6, 37, 5,
                                      36, 4, 35, 3, 34, 2, 33, 1, 32, 0);
  const __m512i hi = _mm512_add_epi16(lo, _mm512_set1_epi16(16));
  for (size_t q = 0; q < rows; ++q)
    for (int c = 0; c < cpad; c += 32) {
      const __m512i x = _mm512_loadu_si512(hwc + q * cpad + c), y = _mm512_loadu_si512(hwc + (q + 1) * cpad + c);
      _mm512_storeu_si512(pairs + (q * cpad + c) * 2, _mm512_permutex2var_epi16(x, lo, y));
      _mm512_storeu_si512(pairs + (q * cpad + c) * 2 + 32, _mm512_permutex2var_epi16(x, hi, y));
    }
}

// A (na planes OH×OW) as bf16 rows of the virtual grid (pitch `pitch`, zero in the spare columns and the tail).
void to_grid(uint16_t* av, int a_row, const float* A, int na, const Grid& g) {
  std::memset(av, 0, static_cast<size_t>(up(na, 16)) * a_row * sizeof(uint16_t));
  for (int a = 0; a < na; ++a)
    for (int y = 0; y < g.OH; ++y) {
      const float* src = A + (static_cast<size_t>(a) * g.OH + y) * g.OW;
      uint16_t* dst = av + static_cast<size_t>(a) * a_row + static_cast<size_t>(y) * g.pitch;
      for (int x = 0; x < g.OW; x += 16) {
        const __mmask16 m = avx512::tail_mask(g.OW - x);
        const __m512i r = round_hi(_mm512_maskz_loadu_ps(m, src + x));
        _mm512_mask_cvtepi32_storeu_epi16(dst + x, m, _mm512_srli_epi32(r, 16));
      }
    }
}

void wgrad_any(float* dK, const float* A, int na, const float* B, size_t bstride, int nb, int OH, int OW, int BH,
               int BW, const size_t* group_base, int groups, const int* group, const int* off, int max_off,
               float* work) {
  const Grid g(OH, OW, BW);
  const int a_row = g.NV32, cpad = up(nb, 32), pair_row = cpad * 4;  // bytes per pair row: cpad × 2 × 2
  const size_t rows = g.rows(max_off);
  float* ctmp = align64(work);
  auto* av = reinterpret_cast<uint16_t*>(ctmp + 16 * 16);
  auto* hwc = av + static_cast<size_t>(up(na, 16)) * a_row;
  auto* pair0 = hwc + (rows + 1) * cpad;
  to_grid(av, a_row, A, na, g);
  const uint16_t* pairs[4];
  for (int k = 0; k < groups; ++k) {
    uint16_t* pk = pair0 + k * rows * cpad * 2;
    to_hwc(hwc, rows + 1, cpad, B + group_base[k], nb, bstride, BH, BW, 0, BW);
    to_pairs(pk, hwc, rows, cpad);
    pairs[k] = pk;
  }
  wgrad_core(dK, av, a_row, na, pairs, pair_row, group, off, nb, g, ctmp);
}
}  // namespace

void corr3x3_wgrad(float* dK, const float* A, const float* B, int na, int nb, int OH, int OW, float* work) {
  const int W = OW + 2;
  int off[9], group[9] = {};
  for (int t = 0; t < 9; ++t) off[t] = (t / 3) * W + t % 3;
  const size_t base[1] = {0};
  wgrad_any(dK, A, na, B, static_cast<size_t>(OH + 2) * W, nb, OH, OW, OH + 2, W, base, 1, group, off, 2 * W + 2,
            work);
}

void corr3x3_s2_wgrad(float* dK, const float* A, const float* phases, int na, int nb, int H, int W, float* work) {
  const int PH = (H + 1) / 2, PW = (W + 1) / 2;
  const size_t plane = static_cast<size_t>(PH) * PW;
  int off[9], group[9];
  for (int t = 0; t < 9; ++t) {
    const int ky = t / 3, kx = t % 3;
    group[t] = (ky & 1) * 2 + (kx & 1), off[t] = (ky >> 1) * PW + (kx >> 1);
  }
  const size_t base[4] = {0, plane, 2 * plane, 3 * plane};
  wgrad_any(dK, A, na, phases, 4 * plane, nb, (H - 3) / 2 + 1, (W - 3) / 2 + 1, PH, PW, base, 4, group, off, PW + 1,
            work);
}

RCAC_REGION_END
RCAC_REGION_END
#else

void conv3x3_valid(float*, const float*, const float*, const float*, int, int, int, int, int, float*, int, int, bool,
                   const float*) {
  throw std::logic_error("bf16::amx: built without AMX");
}
void conv3x3_s2(float*, const float*, const float*, const float*, int, int, int, int, float*, int, int, bool) {
  throw std::logic_error("bf16::amx: built without AMX");
}
void corr3x3_wgrad(float*, const float*, const float*, int, int, int, int, float*) {
  throw std::logic_error("bf16::amx: built without AMX");
}
void corr3x3_s2_wgrad(float*, const float*, const float*, int, int, int, int, float*) {
  throw std::logic_error("bf16::amx: built without AMX");
}

#endif

}  // namespace rcac::nn::bf16::amx
