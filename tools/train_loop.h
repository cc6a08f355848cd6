// train_loop.h — rcac-train's synchronous loop: one environment, one learner, one process, one update per agent
// step after the init burst — SAC-AE's train.py loop over the same learner code the multi-process run uses
// (replay lane in shared memory, RcacLearner, the actor-side Policy loaded from the published block).
// Bit-reproducible from the seed, also across a checkpoint resume. Never leaves its replay segment behind.
#pragma once

#include <string>

#include "common/config.h"

namespace rcac::train {

struct TrainOptions {
  TrainConfig config;
  std::string run_dir;
  bool resume = false;
  bool quiet = false;  // no console lines (tests); the log file is still written
};

// Returns the process exit status: 0 (finished or stopped by SIGINT/SIGTERM with a final checkpoint),
// 3 (a NaN/Inf stopped training; the last good checkpoint is kept), 1 (other errors, logged).
int run_training(const TrainOptions& o);

// Installs SIGINT/SIGTERM handlers that ask the loop to stop at the next agent step.
void install_stop_handlers();

}  // namespace rcac::train
