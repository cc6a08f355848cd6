// tolerance.cpp — port of dm_control utils/rewards.py (_sigmoids and tolerance). Each case carries the
// upstream expression it ports. Must stay scalar and allocation-free: rewards call it every step.
#include "actor/tasks/tolerance.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace rcac {

Sigmoid sigmoid_from_name(std::string_view name) {
  if (name == "gaussian") return Sigmoid::kGaussian;
  if (name == "hyperbolic") return Sigmoid::kHyperbolic;
  if (name == "long_tail") return Sigmoid::kLongTail;
  if (name == "reciprocal") return Sigmoid::kReciprocal;
  if (name == "cosine") return Sigmoid::kCosine;
  if (name == "linear") return Sigmoid::kLinear;
  if (name == "quadratic") return Sigmoid::kQuadratic;
  if (name == "tanh_squared") return Sigmoid::kTanhSquared;
  throw std::invalid_argument("unknown sigmoid '" + std::string(name) + "'");
}

double sigmoid(double x, double v, Sigmoid kind) {
  const bool zero_allowed = kind == Sigmoid::kCosine || kind == Sigmoid::kLinear || kind == Sigmoid::kQuadratic;
  if (zero_allowed ? !(v >= 0.0 && v < 1.0) : !(v > 0.0 && v < 1.0))
    throw std::invalid_argument("tolerance: value_at_margin " + std::to_string(v) + " is out of range for this sigmoid");
  constexpr double kPi = 3.14159265358979323846;
  switch (kind) {
    case Sigmoid::kGaussian: {  // scale = sqrt(-2 log v); exp(-0.5 (x scale)^2)
      const double s = std::sqrt(-2.0 * std::log(v));
      return std::exp(-0.5 * (x * s) * (x * s));
    }
    case Sigmoid::kHyperbolic: {  // scale = arccosh(1/v); 1 / cosh(x scale)
      const double s = std::acosh(1.0 / v);
      return 1.0 / std::cosh(x * s);
    }
    case Sigmoid::kLongTail: {  // scale = sqrt(1/v - 1); 1 / ((x scale)^2 + 1)
      const double s = std::sqrt(1.0 / v - 1.0);
      return 1.0 / ((x * s) * (x * s) + 1.0);
    }
    case Sigmoid::kReciprocal: {  // scale = 1/v - 1; 1 / (|x| scale + 1)
      const double s = 1.0 / v - 1.0;
      return 1.0 / (std::abs(x) * s + 1.0);
    }
    case Sigmoid::kCosine: {  // scale = arccos(2v - 1)/pi; where(|x s| < 1, (1 + cos(pi x s))/2, 0)
      const double u = x * (std::acos(2.0 * v - 1.0) / kPi);
      return std::abs(u) < 1.0 ? (1.0 + std::cos(kPi * u)) / 2.0 : 0.0;
    }
    case Sigmoid::kLinear: {  // scale = 1 - v; where(|x s| < 1, 1 - x s, 0)
      const double u = x * (1.0 - v);
      return std::abs(u) < 1.0 ? 1.0 - u : 0.0;
    }
    case Sigmoid::kQuadratic: {  // scale = sqrt(1 - v); where(|x s| < 1, 1 - (x s)^2, 0)
      const double u = x * std::sqrt(1.0 - v);
      return std::abs(u) < 1.0 ? 1.0 - u * u : 0.0;
    }
    case Sigmoid::kTanhSquared: {  // scale = arctanh(sqrt(1 - v)); 1 - tanh(x scale)^2
      const double t = std::tanh(x * std::atanh(std::sqrt(1.0 - v)));
      return 1.0 - t * t;
    }
  }
  throw std::invalid_argument("tolerance: unknown sigmoid");
}

double tolerance(double x, double lo, double hi, double margin, Sigmoid kind, double value_at_margin) {
  if (lo > hi) throw std::invalid_argument("tolerance: lower bound must be <= upper bound");
  if (margin < 0.0) throw std::invalid_argument("tolerance: margin must be non-negative");
  const bool in_bounds = lo <= x && x <= hi;
  if (margin == 0.0) return in_bounds ? 1.0 : 0.0;
  // Upstream evaluates (and so validates) the sigmoid even for points inside the bounds.
  const double d = in_bounds ? 0.0 : (x < lo ? lo - x : x - hi) / margin;
  const double value = sigmoid(d, value_at_margin, kind);
  return in_bounds ? 1.0 : value;
}

}  // namespace rcac
