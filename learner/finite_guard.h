// finite_guard.h — the learner's NaN/Inf guard: every loss and every gradient block is checked before the
// optimiser step that would spread it into the weights; the error names what went bad. Over several ranks every
// rank stops at the same step, or none does. Never used on hot data
// paths that are not followed by an optimiser step.
#pragma once

#include <span>
#include <stdexcept>
#include <string>
#include <string_view>

#include "learner/gradient_reducer.h"

namespace rcac::learner {

struct NonFiniteError : std::runtime_error {
  NonFiniteError(const std::string& what_name, const std::string& detail, bool every_rank = false)
      : std::runtime_error(what_name + " is not finite (" + detail + ")"), name(what_name), agreed(every_rank) {}
  std::string name;
  bool agreed = false;  // thrown on every rank of a data-parallel run at the same step (check_reduced)
};

// name is only turned into a string when the check fails: a passing check never allocates.
void require_finite(std::string_view name, double value);
void require_finite(std::string_view name, std::span<const float> values);

// The same checks in a learner that may be one rank of several (reducer non-null with ranks > 1): a rank-local
// value that is not finite poisons the reducer's next mean instead of throwing (GradientReducer::poison), and
// check_reduced — on a mean, the same bits on every rank — throws on every rank together (NonFiniteError::agreed),
// naming this rank's own failure where it had one. With one rank they are require_finite, and check_reduced
// checks nothing (the values were checked before the mean).
void check_local(GradientReducer* r, std::string_view name, double value);
void check_local(GradientReducer* r, std::string_view name, std::span<const float> values);
void check_reduced(GradientReducer* r, std::string_view name, std::span<const float> values);

}  // namespace rcac::learner
