// learner_loop.h — the rcac-learner process: attaches to a run's control, replay and weights segments (made by
// rcac-launch), waits for init_steps transitions, performs the init burst, then follows the replay-ratio limiter;
// publishes the actor-side weights every `publish_every` updates, writes its statistics into the control block,
// train.csv, diagnostics.csv (pixel runs, at every eval_every env steps) and checkpoints into the run directory. Never creates or removes a segment and never evaluates.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/config.h"
#include "learner/rank_group.h"

namespace rcac::learner {

struct LearnerProcessOptions {
  TrainConfig config;
  std::string run_dir;
  std::string run_id;
  bool resume = false;  // load the learner's state from the newest intact checkpoint in run_dir
  int64_t resume_at = -1;  // ≥ 0: the newest of an update ≤ it (the update every rank holds, rcac-launch's choice)
  bool quiet = false;   // no console log lines
  // Pixel runs: the probe set of the diagnostics (actor/probe_set.h; made by the caller, which can render). Empty:
  // diagnostics.csv has no probe error (0).
  std::vector<uint8_t> probe;
  // A run over several ranks (mpirun rcac-launch): this node's learner is one data-parallel rank of the group.
  // Every loop iteration agrees with the other ranks (stop, ready, ranks table); rank 0 alone writes train.csv and
  // diagnostics.csv; every rank writes the ranks table into its control block and checkpoints into its own run
  // directory. Null: one node.
  RankGroup* group = nullptr;
  // Set to true where every rank of the group ends the same way at the same point (a stop, a non-finite mean, the
  // ranks' refusal or divergence): any other non-zero exit leaves the other ranks inside a collective, and the
  // caller must abort the job (MPI_Abort).
  bool* exit_agreed = nullptr;
};

// Exit status: 0 stopped on request (final checkpoint written), 3 non-finite loss (no checkpoint after it; the run
// is marked failed), 4 the segments are missing or do not match, 2 the ranks' configurations or layouts differ,
// 1 other errors (the ranks' states diverged, their resume points differ). All are logged to
// <run_dir>/learner.log.
int run_learner_process(const LearnerProcessOptions& o);
// The learner's stop handlers (SIGINT/SIGTERM/SIGHUP/SIGUSR1 only set the stop request), for main to install first
// of all: a signal forwarded while MPI starts or the config is read would otherwise kill the process (default
// action) with no checkpoint. run_learner_process installs them too.
void install_learner_stop_handlers();
// What every rank of a run must agree on before the first update (RankGroup::compare_lines): the configuration, key
// by key, and the layouts of the segments and checkpoints this build writes. rcac-launch's learners and rcac-train's
// ranks compare it.
std::string start_up_lines(const TrainConfig& c);

}  // namespace rcac::learner
