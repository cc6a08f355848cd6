// gradient_reducer.h — the seam between the update and data-parallel training. With ranks > 1 every optimiser step
// of RcacLearner and SacAgent hands its gradients to the reducer first, which replaces them by their mean over the
// ranks, the same bits on every rank. Single-process runs have none. Never touches parameters or optimiser state.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <span>
#include <string>
#include <string_view>
#include <utility>

namespace rcac::learner {

class GradientReducer {
 public:
  virtual ~GradientReducer() = default;
  // Replaces every element of every span by its mean over the ranks, in one collective; the result has the same
  // bits on every rank. After poison(), this rank's contribution to the next call carries a NaN, so that call's
  // mean is not finite on every rank.
  virtual void average(std::initializer_list<std::span<float>> grads) = 0;
  virtual int rank() const = 0;
  virtual int ranks() const = 0;

  // A rank-local check failed (a loss, a reward, this rank's gradient before the mean): rather than stopping this
  // rank alone — the others would wait in their next collective forever — the next mean is made non-finite
  // everywhere, and the check of that mean stops every rank at the same step. `what` is kept for the message.
  void poison(std::string_view what) {
    if (first_local_.empty()) first_local_ = what;
    pending_ = true;
  }
  // Whether the next average() must carry the NaN (and clears it).
  bool take_poison() { return std::exchange(pending_, false); }
  // The first rank-local failure of this rank ("" where there was none).
  const std::string& first_local_failure() const { return first_local_; }

 private:
  std::string first_local_;
  bool pending_ = false;
};

// Where this learner sits in a data-parallel run: rank `rank` of `ranks`, its batch rows
// [rank·B/ranks, (rank+1)·B/ranks) of the global batch B = batch_size. reducer is null for one rank.
struct DataParallel {
  int rank = 0, ranks = 1;
  GradientReducer* reducer = nullptr;
};

}  // namespace rcac::learner
