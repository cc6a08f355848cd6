// actor_loop.h — the rcac-actor process and the evaluator process of a multi-process run (made by rcac-launch).
// An actor steps one environment, acts (uniform until init_steps agent steps over all actors, then π_cure with
// probability p_curious, else π_task, from its copy of the newest published weights), writes every transition to
// its own replay lane and its counters to its control slot, and follows the replay-ratio limiter. The evaluator
// runs `eval_episodes` deterministic episodes of the newest task policy every `eval_every` env steps.
// Neither ever creates or removes a segment, and neither ever trains.
#pragma once

#include <cstdint>
#include <string>

#include "common/config.h"

namespace rcac {

struct ActorProcessOptions {
  TrainConfig config;
  std::string run_dir, run_id;
  int lane = 0;
  int restart = 0;  // how often this lane's actor was restarted before (changes the seed)
  int rank = 0;     // this node's rank of a run over several (mpirun rcac-launch; changes the seed); checked
                    // against the control block's
};

// The environment seed of lane `lane` after `restart` restarts on rank `rank` (distinct per lane, restart and rank —
// rank 0's are those of a one-node run — and never one of the evaluation seeds seed+1000+k). The actor's warm-up
// actions and exploration noise come from it too, so every rank collects its own experience.
uint32_t actor_seed(const TrainConfig& c, int lane, int restart, int rank = 0);

// Exit status: 0 stopped on request or the run's length reached, 4 segments missing or not matching, 1 other.
int run_actor_process(const ActorProcessOptions& o);

struct EvaluatorProcessOptions {
  TrainConfig config;
  std::string run_dir, run_id;
};

// Appends to <run_dir>/eval.csv (continuing after its last row on a resumed run) and pushes every result into
// the control block. Exit status as run_actor_process; it also ends after the evaluation at the run's length.
int run_evaluator_process(const EvaluatorProcessOptions& o);

}  // namespace rcac
