// limiter.h — the replay-ratio limiter over the control block's counters: the learner may perform update u only
// when u ≤ allowed_updates(agent steps); an actor may take a step only while agent steps < allowed_steps(updates)
// + slack. Waiting sleeps on the control block's futex word, so each side wakes within microseconds of the other
// side's progress (never a sleep of whole milliseconds while the other side moves). Ratio 0 turns it off.
#pragma once

#include <cstdint>

#include "ipc/control.h"

namespace rcac::ipc {

// The schedule a run resumed from a checkpoint taken at (steps, updates) continues with: the fresh run's
// (`fresh`, resumed = false) from those counters on. The updates the fresh schedule allowed by `steps` that the
// checkpoint had not done yet (the rest of an init burst the stop cut short; a learner a few updates behind the
// ratio) are allowed at once; a run stopped before the warm-up's end collects the rest of it first. Without the
// replay's contents the actors first refill init_steps agent steps, then the same updates are allowed. Exact where
// ratio · steps is whole (ratio 1, the paper's); otherwise within one update. While the learner catches up, the
// actors may take up to `slack` steps past the checkpoint.
LimiterParams resumed_schedule(const LimiterParams& fresh, uint64_t steps, uint64_t updates, bool replay_restored);

// Where a run's schedule is: collecting its warm-up (or a resumed run's refill), in the init burst (or the rest of
// it after a resume), or at the ratio. done / total: agent steps of the warm-up (this node's), updates of the burst.
struct SchedulePhase {
  enum Kind { kWarmup, kBurst, kRatio } kind = kRatio;
  uint64_t done = 0, total = 0;
  bool resumed = false;  // the warm-up is a refill, the burst the rest of one
};
SchedulePhase schedule_phase(const ControlBlock& b, uint64_t agent_steps, uint64_t updates);
const char* phase_name(const SchedulePhase& p);  // "warm-up", "init burst", "refill", "rest of the init burst", …

class ReplayRatioLimiter {
 public:
  explicit ReplayRatioLimiter(ControlBlock& block) : b_(block) {}

  // SAC-AE's schedule: nothing before init_steps agent steps, then a burst of init_steps updates, then
  // `ratio` updates per further agent step.
  uint64_t allowed_updates(uint64_t agent_steps) const;
  // Actors collect freely up to init_steps (+ slack); afterwards they follow the learner.
  uint64_t allowed_steps(uint64_t updates) const;

  // Learner: blocks until update number `next_update` (1-based) is allowed, the run stops, or timeout_us passes.
  bool wait_for_update(uint64_t next_update, int64_t timeout_us);
  void update_done();  // updates + 1, wakes actors
  // Actor: blocks until one more agent step is allowed, the run stops, or timeout_us passes.
  bool wait_for_step(int64_t timeout_us);
  void step_done(uint64_t n = 1);  // agent_steps + n, wakes the learner

 private:
  template <class Pred>
  bool wait(Pred ready, int64_t timeout_us);
  void notify();
  ControlBlock& b_;
};

}  // namespace rcac::ipc
