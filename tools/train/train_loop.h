// train_loop.h — rcac-train's synchronous loop: one environment, one learner, one process, one update per agent
// step after the init burst — SAC-AE's train.py loop over the same learner code the multi-process run uses
// (replay lane in shared memory, RcacLearner, the actor-side Policy loaded from the published block).
// Bit-reproducible from the seed, also across a checkpoint resume. Never leaves its replay segment behind.
#pragma once

#include <functional>
#include <string>

#include "common/config.h"
#include "learner/gradient_reducer.h"
#include "learner/rank_group.h"

namespace rcac::train {

struct TrainOptions {
  TrainConfig config;
  std::string run_dir;
  bool resume = false;
  bool quiet = false;  // no console lines (tests); the log file is still written
  // Data-parallel over `ranks` processes (mpirun -np N rcac-train): each rank steps its own environment (seed +
  // 7919·rank) into its own replay, all step in lock-step, every update averages the gradients of the ranks'
  // batch_size / N samples. num_env_steps, init_steps, eval_every and the one-update-per-agent-step schedule count
  // the run's agent steps over all ranks (each rank does N updates per agent step of its own). Rank 0 writes the
  // run directory; rank k its own under <run dir>/rank-<k> (log, checkpoints with its replay and RNGs).
  int rank = 0, ranks = 1;
  learner::GradientReducer* reducer = nullptr;
  learner::RankGroup* group = nullptr;       // the start-up and state-hash comparisons (a collective each call)
  std::function<bool(bool)> any_rank;       // true on every rank if `mine` is true on any (a collective)
  std::function<int64_t(int64_t)> max_rank;  // the largest value over the ranks (a collective)
  // Set to true where every rank ends the same way at the same point (a non-finite mean, the batch that does not
  // split, no checkpoint every rank holds): any other non-zero exit of a rank must abort the job (MPI_Abort).
  bool* exit_agreed = nullptr;
};

// Returns the process exit status: 0 (finished or stopped by SIGINT/SIGTERM with a final checkpoint),
// 3 (a NaN/Inf stopped training; the last good checkpoint is kept), 1 (other errors, logged).
int run_training(const TrainOptions& o);

// Installs SIGINT/SIGTERM handlers that ask the loop to stop at the next agent step.
void install_stop_handlers();

}  // namespace rcac::train
