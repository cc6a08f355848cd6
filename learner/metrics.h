// metrics.h — the run directory's CSV files: train.csv (one row per `train_log_every` updates, the means of the
// window) and eval.csv (one row per evaluation). Rows are flushed as written, so a crash loses at most the open
// window. On resume, rows past the checkpoint are dropped first (truncate_after) so nothing is counted twice.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "common/eval_csv.h"
#include "learner/rcac_update.h"

namespace rcac::learner {

struct StepCounts {
  int64_t env_steps = 0, agent_steps = 0;
};

class TrainCsv {
 public:
  TrainCsv(const std::string& path, int64_t every);
  ~TrainCsv();
  // Adds one update's statistics; writes a row when the window is full.
  void add(const UpdateStats& s, const StepCounts& n);
  static const char* header();
  // The open window, for checkpoints (a resumed run then writes the same rows as an uninterrupted one).
  struct Window {
    int64_t count = 0, actor_count = 0;
    UpdateStats sum;
    double rcure_max = 0;
  };
  const Window& window() const { return w_; }
  void set_window(const Window& w) { w_ = w; }

 private:
  FILE* f_ = nullptr;
  int64_t every_;
  Window w_;
};

using rcac::EvalCsv;
using rcac::EvalRow;
using rcac::open_append;
using rcac::truncate_csv;

}  // namespace rcac::learner
