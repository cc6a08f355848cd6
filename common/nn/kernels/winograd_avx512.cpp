// winograd_avx512.cpp — the kernel of winograd_avx512.h. Three stages per image: the input transform (16 tiles of
// a tile row per vector: each input row is loaded as two spans and split into its even and odd columns), the
// products (for each of the 16 transformed taps: 8 output channels × 48 tiles, 24 zmm accumulators, summed over
// input channels in a fixed order), and the output transform straight into the dense output. Deterministic.
#include "common/nn/kernels/winograd_avx512.h"

#include <algorithm>
#include <stdexcept>

#include "common/nn/kernels/conv3x3_avx512.h"

#include <immintrin.h>

namespace rcac::nn::avx512 {

namespace {
inline int round_up(int n, int m) { return (n + m - 1) / m * m; }
}  // namespace
using winograd::kTileBlock;
using winograd::tiles_pad;
using winograd::v_plane;

size_t winograd_packed_size(int O, int I) { return static_cast<size_t>(16) * round_up(O, kOutBlock) * I; }

size_t winograd_temp_size(int I, int H, int W, int O, int pad) {
  const int TH = (H + 2 * pad - 1) / 2, TW = (W + 2 * pad - 1) / 2;  // ceil(output size / 2)
  return 16 * v_plane(I, tiles_pad(TH * TW)) + static_cast<size_t>(16) * round_up(O, kOutBlock) * kTileBlock;
}

void pack_winograd(float* packed, const float* w, int A, int B, bool transpose_flip) {
  const int O = transpose_flip ? B : A, I = transpose_flip ? A : B;
  const int OB = round_up(O, kOutBlock) / kOutBlock;
  std::fill(packed, packed + winograd_packed_size(O, I), 0.0f);
  for (int o = 0; o < O; ++o)
    for (int i = 0; i < I; ++i) {
      double g[3][3];
      for (int t = 0; t < 9; ++t)
        g[t / 3][t % 3] = kernel_tap(w, B, o, i, t, transpose_flip);
      // G = [1 0 0; ½ ½ ½; ½ −½ ½; 0 0 1]: rows first (Gg, 4×3), then columns ((Gg)Gᵀ, 4×4), in double.
      double gg[4][3], u[4][4];
      for (int c = 0; c < 3; ++c) {
        gg[0][c] = g[0][c];
        gg[1][c] = 0.5 * (g[0][c] + g[1][c] + g[2][c]);
        gg[2][c] = 0.5 * (g[0][c] - g[1][c] + g[2][c]);
        gg[3][c] = g[2][c];
      }
      for (int r = 0; r < 4; ++r) {
        u[r][0] = gg[r][0];
        u[r][1] = 0.5 * (gg[r][0] + gg[r][1] + gg[r][2]);
        u[r][2] = 0.5 * (gg[r][0] - gg[r][1] + gg[r][2]);
        u[r][3] = gg[r][2];
      }
      for (int xn = 0; xn < 16; ++xn)
        packed[((static_cast<size_t>(xn) * OB + o / kOutBlock) * I + i) * kOutBlock + o % kOutBlock] =
            static_cast<float>(u[xn / 4][xn % 4]);
    }
}

#if defined(RCAC_KERNELS_AVX512)
RCAC_AVX512_BEGIN

namespace {
inline __mmask16 lanes(int n) {
  return n >= 16 ? __mmask16(0xFFFF) : n <= 0 ? __mmask16(0) : __mmask16((1u << n) - 1);
}
}  // namespace

namespace winograd {

// V[i][xn][t] = (Bᵀ d B)[xn] of tile t = ty·TW + tx of input channel i; Bᵀ = [1 0 −1 0; 0 1 1 0; 0 −1 1 0; 0 1 0 −1].
// The column half of the transform (d·B) is done once per input row and shared by the two tile rows that
// overlap on it. Rows and columns past the input read as zero (they reach only outputs past the edge, which are
// not stored).
// Only tile rows [ty0, ty1) are transformed.
void input_transform(float* V, const float* in, int I, int H, int W, int pad, int ty0, int ty1, int TW, int tpad) {
  const __m512i even = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
  const __m512i odd = _mm512_setr_epi32(1, 3, 5, 7, 9, 11, 13, 15, 17, 19, 21, 23, 25, 27, 29, 31);
  const size_t plane = static_cast<size_t>(H) * W, pitch = v_plane(I, tpad);
  // The lanes past the last tile ([T, tpad) of each plane) are not cleared: the products there only reach lanes of
  // M that the output transform never reads, and the buffer only ever holds zeros (a fresh vector) or earlier
  // transforms' finite values.
  // A span of 16 columns from real column c (which may be left of the input: the zero border): the lanes inside
  // [0, W) are loaded, consecutively from the row's column max(c, 0), the others are zero.
  auto span = [W](const float* row, int c) {
    if (c >= 0) return _mm512_maskz_loadu_ps(lanes(W - c), row + c);
    const __mmask16 inside = static_cast<__mmask16>(lanes(W - c) & ~lanes(-c));
    return _mm512_maskz_expandloadu_ps(inside, row);
  };
  for (int tx0 = 0; tx0 < TW; tx0 += 16) {
    const int c = 2 * tx0 - pad;
    const __mmask16 m = lanes(TW - tx0);
    for (int i = 0; i < I; ++i) {
      const float* p = in + i * plane;
      // d·B of (padded) input row y: columns 2tx+j (j = 0..3) split from two spans, then [d0−d2, d1+d2, d2−d1,
      // d1−d3]. Rows outside the input are zero.
      auto row_transform = [&](int y, __m512* h) {
        y -= pad;
        if (y < 0 || y >= H) {
          h[0] = h[1] = h[2] = h[3] = _mm512_setzero_ps();
          return;
        }
        const float* row = p + static_cast<size_t>(y) * W;
        const __m512 a = span(row, c), b = span(row, c + 16), a2 = span(row, c + 2), b2 = span(row, c + 18);
        const __m512 d0 = _mm512_permutex2var_ps(a, even, b), d1 = _mm512_permutex2var_ps(a, odd, b);
        const __m512 d2 = _mm512_permutex2var_ps(a2, even, b2), d3 = _mm512_permutex2var_ps(a2, odd, b2);
        h[0] = _mm512_sub_ps(d0, d2), h[1] = _mm512_add_ps(d1, d2), h[2] = _mm512_sub_ps(d2, d1);
        h[3] = _mm512_sub_ps(d1, d3);
      };
      __m512 h0[4], h1[4], h2[4], h3[4];
      row_transform(2 * ty0, h0);
      row_transform(2 * ty0 + 1, h1);
      float* v = V + static_cast<size_t>(i) * tpad + static_cast<size_t>(ty0) * TW + tx0;
      for (int ty = ty0; ty < ty1; ++ty, v += TW) {
        row_transform(2 * ty + 2, h2);
        row_transform(2 * ty + 3, h3);
#pragma GCC unroll 4
        for (int j = 0; j < 4; ++j) {  // Bᵀ·(d·B): rows [h0−h2, h1+h2, h2−h1, h1−h3]
          _mm512_mask_storeu_ps(v + (0 + j) * pitch, m, _mm512_sub_ps(h0[j], h2[j]));
          _mm512_mask_storeu_ps(v + (4 + j) * pitch, m, _mm512_add_ps(h1[j], h2[j]));
          _mm512_mask_storeu_ps(v + (8 + j) * pitch, m, _mm512_sub_ps(h2[j], h1[j]));
          _mm512_mask_storeu_ps(v + (12 + j) * pitch, m, _mm512_sub_ps(h1[j], h3[j]));
        }
#pragma GCC unroll 4
        for (int j = 0; j < 4; ++j) h0[j] = h2[j], h1[j] = h3[j];
      }
    }
  }
}

}  // namespace winograd

namespace {
using winograd::input_transform;
using winograd::output_transform;

// M[ob − ob0][xn][j][k] = Σ_i U[xn][ob][i][j] · V[xn][i][t0 + k] for the 8 channels of each block ob in
// [ob0, ob1) and 48 tiles from t0. The blocks are the inner loop, so each plane's 48 tiles are read from L2 once.
void products(float* M, const float* V, const float* U, int I, int OB, int ob0, int ob1, int tpad, int t0) {
  const size_t vplane = v_plane(I, tpad);
  for (int xn = 0; xn < 16; ++xn)
    for (int ob = ob0; ob < ob1; ++ob) {
      const float* vb = V + xn * vplane + t0;
      const float* ub = U + (static_cast<size_t>(xn) * OB + ob) * I * kOutBlock;
      __m512 acc[kOutBlock][3];
#pragma GCC unroll 8
      for (int j = 0; j < kOutBlock; ++j)
#pragma GCC unroll 3
        for (int k = 0; k < 3; ++k) acc[j][k] = _mm512_setzero_ps();
      for (int i = 0; i < I; ++i) {
        const float* vi = vb + static_cast<size_t>(i) * tpad;
        const __m512 x0 = _mm512_loadu_ps(vi), x1 = _mm512_loadu_ps(vi + 16), x2 = _mm512_loadu_ps(vi + 32);
        const float* ui = ub + static_cast<size_t>(i) * kOutBlock;
#pragma GCC unroll 8
        for (int j = 0; j < kOutBlock; ++j) {
          const __m512 wv = _mm512_set1_ps(ui[j]);
          acc[j][0] = _mm512_fmadd_ps(x0, wv, acc[j][0]);
          acc[j][1] = _mm512_fmadd_ps(x1, wv, acc[j][1]);
          acc[j][2] = _mm512_fmadd_ps(x2, wv, acc[j][2]);
        }
      }
      float* mb = M + (static_cast<size_t>(ob - ob0) * 16 + xn) * kOutBlock * kTileBlock;
#pragma GCC unroll 8
      for (int j = 0; j < kOutBlock; ++j)
#pragma GCC unroll 3
        for (int k = 0; k < 3; ++k) _mm512_storeu_ps(mb + j * kTileBlock + 16 * k, acc[j][k]);
    }
}

}  // namespace

namespace winograd {
// Y = Aᵀ M A, Aᵀ = [1 1 1 0; 0 1 −1 −1], for the tiles [t0, t_end) of channel block ob, stored as 2×2 outputs.
// Runs of ≤ 16 tiles within one tile row are handled together; the two output rows of a run are interleaved
// from the even- and odd-column results.
void output_transform(float* out, const float* M, int t0, int t_end, int ob, int O, int OH, int OW, int TW,
                      const float* bias, bool relu, const float* gate) {
  const __m512i lo = _mm512_setr_epi32(0, 16, 1, 17, 2, 18, 3, 19, 4, 20, 5, 21, 6, 22, 7, 23);
  const __m512i hi = _mm512_setr_epi32(8, 24, 9, 25, 10, 26, 11, 27, 12, 28, 13, 29, 14, 30, 15, 31);
  const size_t out_plane = static_cast<size_t>(OH) * OW;
  for (int t = t0; t < t_end;) {
    const int ty = t / TW, tx = t % TW;
    const int n = std::min({16, TW - tx, t_end - t});
    const __mmask16 mn = lanes(n);
    const int cols = std::min(2 * n, OW - 2 * tx);
    const __mmask16 m_lo = lanes(cols), m_hi = lanes(cols - 16);
    for (int j = 0; j < kOutBlock; ++j) {
      const int o = ob * kOutBlock + j;
      if (o >= O) break;
      __m512 m[16];
      const float* mj = M + static_cast<size_t>(j) * kTileBlock + (t - t0);
#pragma GCC unroll 16
      for (int xn = 0; xn < 16; ++xn) m[xn] = _mm512_maskz_loadu_ps(mn, mj + xn * kOutBlock * kTileBlock);
      __m512 s0[4], s1[4];
#pragma GCC unroll 4
      for (int v = 0; v < 4; ++v) {
        s0[v] = _mm512_add_ps(_mm512_add_ps(m[v], m[4 + v]), m[8 + v]);
        s1[v] = _mm512_sub_ps(_mm512_sub_ps(m[4 + v], m[8 + v]), m[12 + v]);
      }
      const __m512 bj = _mm512_set1_ps(bias ? bias[o] : 0.0f);
      __m512 y[2][2];
      y[0][0] = _mm512_add_ps(_mm512_add_ps(_mm512_add_ps(s0[0], s0[1]), s0[2]), bj);
      y[0][1] = _mm512_add_ps(_mm512_sub_ps(_mm512_sub_ps(s0[1], s0[2]), s0[3]), bj);
      y[1][0] = _mm512_add_ps(_mm512_add_ps(_mm512_add_ps(s1[0], s1[1]), s1[2]), bj);
      y[1][1] = _mm512_add_ps(_mm512_sub_ps(_mm512_sub_ps(s1[1], s1[2]), s1[3]), bj);
      for (int r = 0; r < 2; ++r) {
        const int oy = 2 * ty + r;
        if (oy >= OH) break;
        __m512 a = _mm512_permutex2var_ps(y[r][0], lo, y[r][1]);
        __m512 b = _mm512_permutex2var_ps(y[r][0], hi, y[r][1]);
        if (relu) a = _mm512_max_ps(a, _mm512_setzero_ps()), b = _mm512_max_ps(b, _mm512_setzero_ps());
        const size_t at = o * out_plane + static_cast<size_t>(oy) * OW + 2 * tx;
        if (gate) {  // keep only where the gate is positive (a ReLU's backward)
          const __m512 ga = _mm512_maskz_loadu_ps(m_lo, gate + at), gb = _mm512_maskz_loadu_ps(m_hi, gate + at + 16);
          a = _mm512_maskz_mov_ps(_mm512_cmp_ps_mask(ga, _mm512_setzero_ps(), _CMP_GT_OQ), a);
          b = _mm512_maskz_mov_ps(_mm512_cmp_ps_mask(gb, _mm512_setzero_ps(), _CMP_GT_OQ), b);
        }
        _mm512_mask_storeu_ps(out + at, m_lo, a);
        _mm512_mask_storeu_ps(out + at + 16, m_hi, b);
      }
    }
    t += n;
  }
}
}  // namespace winograd

void conv3x3_winograd(float* out, const float* in, const float* packed, const float* bias, int I, int H, int W, int O,
                      float* temp, int block_begin, int block_end, bool relu, const float* gate, int pad, int part,
                      int parts) {
  const int OH = H + 2 * pad - 2, OW = W + 2 * pad - 2, TH = (OH + 1) / 2, TW = (OW + 1) / 2, T = TH * TW;
  const int tpad = tiles_pad(T);
  const int OB = round_up(O, kOutBlock) / kOutBlock;
  if (block_end < 0 || block_end > OB) block_end = OB;
  // This part's tile rows: an equal share of them, the first parts taking one more when they do not divide.
  const int ty0 = part * (TH / parts) + std::min(part, TH % parts);
  const int ty1 = ty0 + TH / parts + (part < TH % parts ? 1 : 0);
  const int t_begin = ty0 * TW, t_end = ty1 * TW;
  float* V = temp;
  float* M = temp + 16 * v_plane(I, tpad);
  input_transform(V, in, I, H, W, pad, ty0, ty1, TW, tpad);
  for (int t0 = t_begin; t0 < t_end; t0 += kTileBlock) {
    products(M, V, packed, I, OB, block_begin, block_end, tpad, t0);
    for (int ob = block_begin; ob < block_end; ++ob)
      output_transform(out, M + static_cast<size_t>(ob - block_begin) * 16 * kOutBlock * kTileBlock, t0,
                       std::min(t0 + kTileBlock, t_end), ob, O, OH, OW, TW, bias, relu, gate);
  }
}

RCAC_REGION_END
#else

void conv3x3_winograd(float*, const float*, const float*, const float*, int, int, int, int, float*, int, int, bool,
                      const float*, int, int, int) {
  throw std::logic_error("conv3x3_winograd: built without AVX-512");
}

#endif

}  // namespace rcac::nn::avx512
