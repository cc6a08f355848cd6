// tolerance.h — dm_control's rewards.tolerance (utils/rewards.py) for scalars, every sigmoid of dmc-tasks.md §1.7.
// Pure functions; invalid arguments (lo > hi, margin < 0, value_at_margin outside the sigmoid's range) throw.
#pragma once

#include <string_view>

namespace rcac {

enum class Sigmoid { kGaussian, kHyperbolic, kLongTail, kReciprocal, kCosine, kLinear, kQuadratic, kTanhSquared };

Sigmoid sigmoid_from_name(std::string_view name);  // "gaussian", "long_tail", ... ; throws on an unknown name

// f(d) with f(0) = 1 and f(1) = value_at_margin, for d >= 0 (the scaled distance outside the bounds).
double sigmoid(double d, double value_at_margin, Sigmoid kind);

// 1 inside [lo, hi]; 0 outside when margin == 0; otherwise sigmoid((distance outside) / margin).
double tolerance(double x, double lo, double hi, double margin = 0.0, Sigmoid kind = Sigmoid::kGaussian,
                 double value_at_margin = 0.1);

}  // namespace rcac
