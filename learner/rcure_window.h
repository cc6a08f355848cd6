// rcure_window.h — r_cure by who led to o over the updates since the last diagnostics row: the sums over every
// sampled transition (RcureBySource, what diagnostics.csv's means are) and, per distinct observation o (its lane and
// newest slot), the sum and count of its samples, for the number of distinct states behind each mean and a standard
// error with the states as the units (a state drawn a hundred times is one state, not a hundred). A measurement
// only: it never changes the learner, the replay or a batch.
#pragma once

#include <cstdint>
#include <string>
#include <unordered_map>

#include "common/action_source.h"
#include "ipc/replay.h"
#include "learner/rcac_update.h"

namespace rcac::learner {

class RcureWindow {
 public:
  // After learner.update(b): books the batch's r_cure (the learner's last_rcure_by_source) and its per-row J.
  void add(const RcacLearner& learner, const ipc::SampleBatch& b);
  const RcureBySource& totals() const { return totals_; }
  RcureBySource& totals() { return totals_; }  // restored from a checkpoint's "loop.rcure_window.v3"

  struct Source {
    int64_t states = 0;  // distinct observations sampled
    // The standard error of the window's mean (whole stack, newest frame) with the states as clusters:
    // sqrt(k / (k − 1) · Σ_i (S_i − n_i · m)²) / Σ_i n_i over the k states (S_i, n_i: a state's sum and samples; m
    // the mean). NaN below 2 states.
    double se = 0, se_new = 0;
  };
  Source of(ActionSource s) const;
  // Whether the per-state part counts every sample of the totals (false after a resume from a checkpoint written
  // before it existed, until the next row).
  bool complete() const { return complete_; }
  void clear();

  // The per-state part as bytes (rcac-train's "loop.rcure_states"; states in key order, so equal windows give equal
  // bytes); load throws std::runtime_error on bytes of another length or layout.
  std::string save() const;
  void load(const std::string& bytes);
  void mark_incomplete() { complete_ = false; }
  // The per-state part dropped and marked incomplete (a replay refilled after a resume: its slot numbers restart,
  // so the window's keys would name other states).
  void forget_states() {
    states_.clear();
    complete_ = false;
  }

 private:
  struct State {
    double sum = 0, sum_new = 0;
    int64_t n = 0;
    int32_t source = 0;
    int32_t pad = 0;
  };
  RcureBySource totals_;
  std::unordered_map<uint64_t, State> states_;  // key: lane << 40 | o's newest slot index
  bool complete_ = true;
};

}  // namespace rcac::learner
