// winograd_tiles.cpp — the Cook–Toom construction of F(m, 3) and the scalar correlation models of winograd_tiles.h.
// Never used by a layer; nothing here is timed.
#include "tools/bench/winograd_tiles.h"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "common/nn/bf16.h"

namespace rcac::bench {

namespace {
// Coefficients (x⁰ first) of Π (x − r) over the given roots.
std::vector<double> poly_from_roots(const std::vector<double>& roots) {
  std::vector<double> c{1.0};
  for (const double r : roots) {
    std::vector<double> next(c.size() + 1, 0.0);
    for (size_t k = 0; k < c.size(); ++k) next[k + 1] += c[k], next[k] -= r * c[k];
    c = next;
  }
  return c;
}
double power(double x, int k) {
  double v = 1.0;
  for (int i = 0; i < k; ++i) v *= x;
  return v;
}
template <class T>
T maybe_round(T v, bool round_bf16) {
  if constexpr (std::is_same_v<T, float>) return round_bf16 ? nn::bf16::round(v) : v;
  return v;
}
void check_shape(int I, int H, int W, int O) {
  if (I < 1 || O < 1 || H < 3 || W < 3)
    throw std::invalid_argument("winograd_tiles: a 3x3 valid correlation needs I, O >= 1 and H, W >= 3");
}
// v as hi (+ lo) in bf16 as r says; lo is 0 where r does not split this operand.
template <class T>
void split(T v, bool round_bf16, bool two_parts, T* hi, T* lo) {
  *hi = maybe_round(v, round_bf16);
  *lo = two_parts ? maybe_round(static_cast<T>(v - *hi), round_bf16) : T(0);
}
// C (R×N) = A (R×K) · op(B): op(B)[k][c] = B[c·K + k] where tb (B stored N×K), else B[k·N + c]; each sum from
// k = 0 up, in T.
template <class T>
void mul(const T* A, const T* B, int R, int N, int K, bool tb, T* C) {
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < N; ++c) {
      T s = 0;
      for (int k = 0; k < K; ++k) s += A[r * K + k] * (tb ? B[c * K + k] : B[k * N + c]);
      C[r * N + c] = s;
    }
}
}  // namespace

const char* rounding_name(Rounding r) {
  switch (r) {
    case Rounding::kNone: return "fp32";
    case Rounding::kBf16: return "U, V in bf16";
    case Rounding::kSplitU: return "U split, V in bf16";
    case Rounding::kSplitV: return "U in bf16, V split";
    case Rounding::kSplitUV: return "U, V split";
  }
  return "?";
}
int bf16_products(Rounding r) {
  return r == Rounding::kNone ? 0 : r == Rounding::kBf16 ? 1 : r == Rounding::kSplitUV ? 3 : 2;
}

// The linear convolution s = g ∗ h (g of 3 taps, h of m) by evaluation at the α − 1 points and ∞ and Lagrange
// interpolation is s = C [(E_g g) ⊙ (E_h h)]; the correlation y_i = Σ_k g_k d_{i+k} is its transpose in h:
// y = E_hᵀ [(E_g g) ⊙ (Cᵀ d)]. So Aᵀ = E_hᵀ, G = E_g with each row's Lagrange denominator, Bᵀ = Cᵀ without it.
WinogradTransforms winograd_transforms(int m) {
  static const double kPoints[] = {0.0, 1.0, -1.0, 2.0, -2.0, 0.5, -0.5, 3.0, -3.0};
  if (m < 2 || m > 8) throw std::invalid_argument("winograd_transforms: m must be 2 to 8, not " + std::to_string(m));
  WinogradTransforms t;
  t.m = m, t.alpha = m + 2;
  const int a = t.alpha, np = a - 1;  // finite points
  const std::vector<double> p(kPoints, kPoints + np);
  t.At.assign(static_cast<size_t>(m) * a, 0.0);
  t.G.assign(static_cast<size_t>(a) * 3, 0.0);
  t.Bt.assign(static_cast<size_t>(a) * a, 0.0);
  for (int j = 0; j < np; ++j) {
    std::vector<double> others;
    double denom = 1.0;
    for (int l = 0; l < np; ++l)
      if (l != j) others.push_back(p[l]), denom *= p[j] - p[l];
    const std::vector<double> c = poly_from_roots(others);  // degree α − 2
    for (int n = 0; n < a - 1; ++n) t.Bt[static_cast<size_t>(j) * a + n] = c[n];
    for (int k = 0; k < 3; ++k) t.G[static_cast<size_t>(j) * 3 + k] = power(p[j], k) / denom;
    for (int i = 0; i < m; ++i) t.At[static_cast<size_t>(i) * a + j] = power(p[j], i);
  }
  const std::vector<double> M = poly_from_roots(p);  // degree α − 1: the point at ∞
  for (int n = 0; n < a; ++n) t.Bt[static_cast<size_t>(a - 1) * a + n] = M[n];
  t.G[static_cast<size_t>(a - 1) * 3 + 2] = 1.0;
  t.At[static_cast<size_t>(m - 1) * a + (a - 1)] = 1.0;
  return t;
}

template <class T>
std::vector<T> winograd_correlate(const T* in, const T* w, int I, int H, int W, int O, int m, Rounding rounding) {
  check_shape(I, H, W, O);
  if (!std::is_same_v<T, float> && rounding != Rounding::kNone)
    throw std::invalid_argument("winograd_correlate: only the float model rounds");
  const bool round_bf16 = rounding != Rounding::kNone,
             split_u = rounding == Rounding::kSplitU || rounding == Rounding::kSplitUV,
             split_v = rounding == Rounding::kSplitV || rounding == Rounding::kSplitUV;
  const WinogradTransforms tr = winograd_transforms(m);
  const int a = tr.alpha, OH = H - 2, OW = W - 2, TY = (OH + m - 1) / m, TX = (OW + m - 1) / m;
  const size_t aa = static_cast<size_t>(a) * a, tiles = static_cast<size_t>(TY) * TX;
  std::vector<T> At(tr.At.begin(), tr.At.end()), G(tr.G.begin(), tr.G.end()), Bt(tr.Bt.begin(), tr.Bt.end());
  // U[o][i] = G g Gᵀ and V[i][tile] = Bᵀ d B, each α × α, as hi (+ lo) parts.
  std::vector<T> U(static_cast<size_t>(O) * I * aa), V(static_cast<size_t>(I) * tiles * aa), tmp(aa), full(aa);
  std::vector<T> Ulo(U.size()), Vlo(V.size());
  for (size_t oi = 0; oi < static_cast<size_t>(O) * I; ++oi) {
    mul(G.data(), w + oi * 9, a, 3, 3, false, tmp.data());  // G g
    mul(tmp.data(), G.data(), a, a, 3, true, full.data());  // (G g) Gᵀ
    for (size_t e = 0; e < aa; ++e) split(full[e], round_bf16, split_u, &U[oi * aa + e], &Ulo[oi * aa + e]);
  }
  std::vector<T> d(aa);
  for (int i = 0; i < I; ++i)
    for (int ty = 0; ty < TY; ++ty)
      for (int tx = 0; tx < TX; ++tx) {
        for (int r = 0; r < a; ++r)
          for (int c = 0; c < a; ++c) {
            const int y = ty * m + r, x = tx * m + c;
            d[r * a + c] = y < H && x < W ? in[(static_cast<size_t>(i) * H + y) * W + x] : T(0);
          }
        mul(Bt.data(), d.data(), a, a, a, false, tmp.data());      // Bᵀ d
        mul(tmp.data(), Bt.data(), a, a, a, true, full.data());    // (Bᵀ d) B
        const size_t at = (static_cast<size_t>(i) * tiles + static_cast<size_t>(ty) * TX + tx) * aa;
        for (size_t e = 0; e < aa; ++e) split(full[e], round_bf16, split_v, &V[at + e], &Vlo[at + e]);
      }
  std::vector<T> out(static_cast<size_t>(O) * OH * OW), acc(aa), am(static_cast<size_t>(m) * a), y(m * m);
  for (int o = 0; o < O; ++o)
    for (size_t tile = 0; tile < tiles; ++tile) {
      std::fill(acc.begin(), acc.end(), T(0));
      for (int i = 0; i < I; ++i) {
        const size_t ui = (static_cast<size_t>(o) * I + i) * aa, vi = (static_cast<size_t>(i) * tiles + tile) * aa;
        for (size_t e = 0; e < aa; ++e) {
          acc[e] += U[ui + e] * V[vi + e];  // each product exact in fp32 where both are bf16
          if (split_v) acc[e] += U[ui + e] * Vlo[vi + e];
          if (split_u) acc[e] += Ulo[ui + e] * V[vi + e];
        }
      }
      mul(At.data(), acc.data(), m, a, a, false, am.data());  // Aᵀ acc
      mul(am.data(), At.data(), m, m, a, true, y.data());     // (Aᵀ acc) A
      const int ty = static_cast<int>(tile) / TX, tx = static_cast<int>(tile) % TX;
      for (int r = 0; r < m; ++r)
        for (int c = 0; c < m; ++c)
          if (ty * m + r < OH && tx * m + c < OW)
            out[(static_cast<size_t>(o) * OH + ty * m + r) * OW + tx * m + c] = y[r * m + c];
    }
  return out;
}

template <class T>
std::vector<T> direct_correlate(const T* in, const T* w, int I, int H, int W, int O, bool round_bf16) {
  check_shape(I, H, W, O);
  const int OH = H - 2, OW = W - 2;
  std::vector<T> x(in, in + static_cast<size_t>(I) * H * W), k(w, w + static_cast<size_t>(O) * I * 9);
  for (T& v : x) v = maybe_round(v, round_bf16);
  for (T& v : k) v = maybe_round(v, round_bf16);
  std::vector<T> out(static_cast<size_t>(O) * OH * OW, T(0));
  for (int o = 0; o < O; ++o)
    for (int i = 0; i < I; ++i)
      for (int t = 0; t < 9; ++t) {
        const T kv = k[(static_cast<size_t>(o) * I + i) * 9 + t];
        const T* src = x.data() + (static_cast<size_t>(i) * H + t / 3) * W + t % 3;
        T* dst = out.data() + static_cast<size_t>(o) * OH * OW;
        for (int y = 0; y < OH; ++y)
          for (int xx = 0; xx < OW; ++xx) dst[y * OW + xx] += kv * src[y * W + xx];
      }
  return out;
}

template std::vector<float> winograd_correlate(const float*, const float*, int, int, int, int, int, Rounding);
template std::vector<double> winograd_correlate(const double*, const double*, int, int, int, int, int, Rounding);
template std::vector<float> direct_correlate(const float*, const float*, int, int, int, int, bool);
template std::vector<double> direct_correlate(const double*, const double*, int, int, int, int, bool);

}  // namespace rcac::bench
