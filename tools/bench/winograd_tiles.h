// winograd_tiles.h — the Winograd F(m, 3) transforms for any output tile m from 2 to 8 (Cook–Toom on the points 0,
// ±1, ±2, ±1/2, ±3, the first m + 1 of them, and ∞) and a scalar model of a stride-1 3×3 valid correlation through
// F(m×m, 3×3) whose transformed operands U = G g Gᵀ and V = Bᵀ d B are kept in fp32, rounded to bf16 once (as the
// bf16 Winograd kernel rounds them), or split — U, V or both — into a bf16 high part and a bf16 remainder (two or
// three products where one would do); beside it the same correlation direct, x and w rounded to bf16 or not. For `rcac-bench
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
// m from 2 to 8; throws std::invalid_argument otherwise.
WinogradTransforms winograd_transforms(int m);

// How the transformed operands enter the products.
enum class Rounding {
  kNone,     // fp32 U and V: one fp32 product
  kBf16,     // U and V rounded to bf16: one bf16 product (bf16::conv3x3_winograd for m = 2)
  kSplitU,   // U = U_hi + U_lo in bf16, V in bf16: U_hi·V + U_lo·V, two bf16 products
  kSplitV,   // U in bf16, V = V_hi + V_lo in bf16: U·V_hi + U·V_lo, two bf16 products
  kSplitUV,  // both split: U_hi·V_hi + U_hi·V_lo + U_lo·V_hi, three bf16 products
};
const char* rounding_name(Rounding r);
int bf16_products(Rounding r);  // bf16 products per transformed element (0 for kNone)

// out (O planes of (H−2)×(W−2)) = the valid correlation of in (I planes H×W, H, W ≥ 3) with w (O × I × 3 × 3), no
// bias. T = double: exact arithmetic (the construction's check; r must be kNone). T = float: fp32 transforms and
// sums, the transformed operands as r says.
template <class T>
std::vector<T> winograd_correlate(const T* in, const T* w, int I, int H, int W, int O, int m, Rounding r);
// The same, direct: in and w rounded to bf16 where round_bf16 (the model of the direct bf16 kernels), sums in T.
template <class T>
std::vector<T> direct_correlate(const T* in, const T* w, int I, int H, int W, int O, bool round_bf16);

}  // namespace rcac::bench
