// finite_guard.cpp — x − x is 0 for every finite x and NaN otherwise, so one vectorisable sum finds any NaN/Inf.
#include "learner/finite_guard.h"

#include <cmath>
#include <cstdint>

namespace rcac::learner {

void require_finite(std::string_view name, double value) {
  if (!std::isfinite(value)) throw NonFiniteError(std::string(name), "value " + std::to_string(value));
}

void require_finite(std::string_view name, std::span<const float> values) {
  float acc = 0.0f;
  const int64_t n = static_cast<int64_t>(values.size());
  const float* v = values.data();
#pragma omp simd reduction(+ : acc)
  for (int64_t i = 0; i < n; ++i) acc += v[i] - v[i];
  if (std::isfinite(acc)) return;
  for (int64_t i = 0; i < n; ++i)
    if (!std::isfinite(v[i]))
      throw NonFiniteError(std::string(name), "element " + std::to_string(i) + " of " + std::to_string(n) + " is " +
                                     std::to_string(v[i]));
}

namespace {
bool finite(std::span<const float> values) {
  float acc = 0.0f;
  const int64_t n = static_cast<int64_t>(values.size());
  const float* v = values.data();
#pragma omp simd reduction(+ : acc)
  for (int64_t i = 0; i < n; ++i) acc += v[i] - v[i];
  return std::isfinite(acc);
}
bool shared(const GradientReducer* r) { return r && r->ranks() > 1; }
}  // namespace

void check_local(GradientReducer* r, std::string_view name, double value) {
  if (!shared(r)) return require_finite(name, value);
  if (!std::isfinite(value)) r->poison(std::string(name) + " (value " + std::to_string(value) + ")");
}

void check_local(GradientReducer* r, std::string_view name, std::span<const float> values) {
  if (!shared(r)) return require_finite(name, values);
  if (!finite(values)) r->poison(std::string(name) + " (rank " + std::to_string(r->rank()) + "'s own)");
}

void check_reduced(GradientReducer* r, std::string_view name, std::span<const float> values) {
  if (!shared(r) || finite(values)) return;
  const std::string& mine = r->first_local_failure();
  throw NonFiniteError(std::string(name) + " (the ranks' mean)",
                       mine.empty() ? "another rank's value was not finite: its learner.log names it"
                                    : "this rank's " + mine + " was not",
                       true);
}

}  // namespace rcac::learner
