// gradient_reducer.h — the seam between the update and data-parallel training. With ranks > 1 every optimiser step
// of RcacLearner and SacAgent hands its gradients to the reducer first, which replaces them by their mean over the
// ranks, the same bits on every rank. Single-process runs have none. Never touches parameters or optimiser state.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <span>

namespace rcac::learner {

class GradientReducer {
 public:
  virtual ~GradientReducer() = default;
  // Replaces every element of every span by its mean over the ranks, in one collective; the result has the same
  // bits on every rank.
  virtual void average(std::initializer_list<std::span<float>> grads) = 0;
  virtual int rank() const = 0;
  virtual int ranks() const = 0;
};

// Where this learner sits in a data-parallel run: rank `rank` of `ranks`, its batch rows
// [rank·B/ranks, (rank+1)·B/ranks) of the global batch B = batch_size. reducer is null for one rank.
struct DataParallel {
  int rank = 0, ranks = 1;
  GradientReducer* reducer = nullptr;
};

}  // namespace rcac::learner
