// launcher.h — rcac-launch: one multi-process run. Creates the run directory and the run's segments (control,
// replay, weights, gallery), spawns rcac-learner, `actors` rcac-actor processes and the evaluator, shows one live
// status line, restarts dead actors (back-off, a limit per lane), stops everything on SIGINT/SIGTERM, a time
// limit, the run's end or the learner's death, and removes the segments it made. Never trains or acts itself.
#pragma once

#include <string>

#include "common/config.h"
#include "ipc/run_id.h"

namespace rcac::tools {

struct LaunchOptions {
  TrainConfig config;
  std::string run_dir;
  bool resume = false;
  double seconds = 0;       // > 0: stop (cleanly, with a final checkpoint) after this long
  bool quiet = false;       // no status line and no log lines on the console
  bool eval = true;         // false: no evaluator process (benchmarks)
  std::string bin_dir;      // where rcac-learner and rcac-actor are; empty: beside this executable
  // One node of a run over `ranks` (mpirun -np N rcac-launch; tools/launch/rank_env.h): its own segments
  // (<run id>-r<rank>), actors, replay shard and learner rank; the evaluator and the run's files on rank 0 only,
  // rank k's logs and checkpoints in <run_dir>/rank-<k>. Its limiter holds the node's share of the replay ratio.
  int rank = 0, ranks = 1;
  bool mpi_task = false;  // started by mpirun / srun (RankEnv::launched): its CPU binding is the launcher's
};

// The run's segment names: ipc/run_id.h.
using ipc::node_run_id;
using ipc::run_id_for;

// Exit status: 0 finished or stopped cleanly (final checkpoint written, segments removed), 1 the learner died or
// an actor exceeded its restarts (resumable with --resume), 2 refused (bad config, run directory or live
// segments), 3 the learner stopped on a non-finite loss.
int run_launch(const LaunchOptions& o);

// SIGINT/SIGTERM ask run_launch to stop the run.
void install_launch_signal_handlers();

}  // namespace rcac::tools
