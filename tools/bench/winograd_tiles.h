// winograd_tiles.h — the Winograd F(m, 3) transforms for any even output tile m (Cook–Toom on the points 0, ±1,
// ±2, ±1/2, … and ∞) and a scalar model of a stride-1 3×3 valid correlation through F(m×m, 3×3), with the
// transformed operands U = G g Gᵀ and V = Bᵀ d B rounded to bf16 as the bf16 Winograd kernel rounds them (or not);
// beside it the same correlation direct, its operands x and w rounded to bf16 (or not). For `rcac-bench
// winograd-error` and its test: slow scalar loops, never used by a layer.
#pragma once

#include <vector>

namespace rcac::bench {

struct WinogradTransforms {
  int m = 0, alpha = 0;   // output tile m, input tile α = m + 2
  std::vector<double> At;  // m × α: the output transform
  std::vector<double> G;   // α × 3: the weight transform
  std::vector<double> Bt;  // α × α: the input transform
};
// m ∈ {2, 4, 6, 8}: the points 0, 1, −1, 2, −2, 1/2, −1/2, 3, −3 (the first m + 1 of them) and ∞.
WinogradTransforms winograd_transforms(int m);

// out (O planes of (H−2)×(W−2)) = the valid correlation of in (I planes H×W) with w (O × I × 3 × 3), no bias.
// T = double: exact arithmetic for the construction's check. T = float: fp32 transforms and sums, the
// transformed operands rounded to bf16 where round_bf16 (the model of bf16::conv3x3_winograd).
template <class T>
std::vector<T> winograd_correlate(const T* in, const T* w, int I, int H, int W, int O, int m, bool round_bf16);
// The same, direct: in and w rounded to bf16 where round_bf16 (the model of the direct bf16 kernels), sums in T.
template <class T>
std::vector<T> direct_correlate(const T* in, const T* w, int I, int H, int W, int O, bool round_bf16);

}  // namespace rcac::bench
