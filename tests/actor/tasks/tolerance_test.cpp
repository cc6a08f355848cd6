// tolerance_test.cpp — tolerance() for every sigmoid against the closed forms of dmc-tasks.md §1.7, written
// independently here (v^(d²) for gaussian, etc.), plus bounds, margin 0 and the argument errors.
#include <gtest/gtest.h>

#include <cmath>

#include "actor/tasks/tolerance.h"

namespace rcac {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Case {
  Sigmoid kind;
  double v;
  double (*expected)(double d, double v);
};

const Case kCases[] = {
    {Sigmoid::kGaussian, 0.1, [](double d, double v) { return std::pow(v, d * d); }},
    {Sigmoid::kHyperbolic, 0.1, [](double d, double v) { return 1.0 / std::cosh(d * std::acosh(1.0 / v)); }},
    {Sigmoid::kLongTail, 0.1, [](double d, double v) { return 1.0 / (d * d * (1.0 / v - 1.0) + 1.0); }},
    {Sigmoid::kReciprocal, 0.1, [](double d, double v) { return 1.0 / (d * (1.0 / v - 1.0) + 1.0); }},
    {Sigmoid::kCosine, 0.1,
     [](double d, double v) {
       const double u = d * std::acos(2 * v - 1) / kPi;
       return u < 1 ? (1 + std::cos(kPi * u)) / 2 : 0.0;
     }},
    {Sigmoid::kLinear, 0.1, [](double d, double v) { return d * (1 - v) < 1 ? 1 - d * (1 - v) : 0.0; }},
    {Sigmoid::kQuadratic, 0.0, [](double d, double v) { return d * d * (1 - v) < 1 ? 1 - d * d * (1 - v) : 0.0; }},
    {Sigmoid::kTanhSquared, 0.1,
     [](double d, double v) {
       const double t = std::tanh(d * std::atanh(std::sqrt(1 - v)));
       return 1 - t * t;
     }},
};

TEST(Tolerance, EverySigmoidMatchesItsClosedFormOutsideTheBounds) {
  for (const auto& c : kCases) {
    for (double d : {0.0, 0.25, 0.5, 1.0, 1.5, 3.0}) {
      // x above the upper bound 1 by d*margin, margin 2
      EXPECT_NEAR(tolerance(1.0 + 2.0 * d, -1.0, 1.0, 2.0, c.kind, c.v), c.expected(d, c.v), 1e-14)
          << "sigmoid " << static_cast<int>(c.kind) << " d " << d;
      // symmetric below the lower bound
      EXPECT_NEAR(tolerance(-1.0 - 2.0 * d, -1.0, 1.0, 2.0, c.kind, c.v), c.expected(d, c.v), 1e-14);
    }
  }
}

TEST(Tolerance, EverySigmoidIsOneAtTheBoundAndValueAtMarginOneMarginAway) {
  for (const auto& c : kCases) {
    EXPECT_DOUBLE_EQ(sigmoid(0.0, c.v, c.kind), 1.0);
    EXPECT_NEAR(sigmoid(1.0, c.v, c.kind), c.v, 1e-12) << static_cast<int>(c.kind);
  }
}

TEST(Tolerance, InsideTheInclusiveBoundsIsOne) {
  EXPECT_EQ(tolerance(0.0, 0.0, 0.0), 1.0);
  EXPECT_EQ(tolerance(0.06, 0.0, 0.06), 1.0);
  EXPECT_EQ(tolerance(-2.0, -2.0, 5.0, 1.0, Sigmoid::kLinear, 0.5), 1.0);
}

TEST(Tolerance, ZeroMarginIsAStepFunction) {
  EXPECT_EQ(tolerance(0.0600001, 0.0, 0.06), 0.0);
  EXPECT_EQ(tolerance(-1e-12, 0.0, 0.06), 0.0);
}

TEST(Tolerance, RejectsInvalidArguments) {
  EXPECT_THROW(tolerance(0.0, 1.0, 0.0), std::invalid_argument);                                // lo > hi
  EXPECT_THROW(tolerance(0.0, 0.0, 1.0, -1.0), std::invalid_argument);                          // margin < 0
  EXPECT_THROW(tolerance(5.0, 0.0, 1.0, 1.0, Sigmoid::kGaussian, 0.0), std::invalid_argument);  // v must be > 0
  EXPECT_THROW(tolerance(5.0, 0.0, 1.0, 1.0, Sigmoid::kLinear, 1.0), std::invalid_argument);    // v must be < 1
  // upstream validates value_at_margin even for a point inside the bounds
  EXPECT_THROW(tolerance(0.5, 0.0, 1.0, 1.0, Sigmoid::kGaussian, 1.5), std::invalid_argument);
  EXPECT_NO_THROW(tolerance(5.0, 0.0, 1.0, 1.0, Sigmoid::kQuadratic, 0.0));
  EXPECT_THROW(sigmoid_from_name("sigmoidal"), std::invalid_argument);
  EXPECT_EQ(sigmoid_from_name("long_tail"), Sigmoid::kLongTail);
}

TEST(Tolerance, CartpoleTermsMatchTheSpecsWorkedForms) {
  // centered = (1 + 0.1^((x/2)^2))/2 ; small_control = (4 + (1 - u^2))/5 for |u| < 1
  for (double x : {0.0, 0.3, 1.1, -1.7})
    EXPECT_NEAR(tolerance(x, 0, 0, 2.0), std::pow(0.1, (x / 2) * (x / 2)), 1e-15);
  for (double u : {0.0, 0.5, -0.9})
    EXPECT_NEAR(tolerance(u, 0, 0, 1.0, Sigmoid::kQuadratic, 0.0), 1 - u * u, 1e-15);
  EXPECT_EQ(tolerance(1.0, 0, 0, 1.0, Sigmoid::kQuadratic, 0.0), 0.0);
}

}  // namespace
}  // namespace rcac
