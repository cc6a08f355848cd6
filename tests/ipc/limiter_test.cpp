// limiter_test.cpp — the replay-ratio limiter's schedule worked by hand: SAC-AE's (wait, burst, ratio) for a fresh
// run, and a resumed run's (the checkpoint's counters as origin, a refill of the replay first, no second burst), and
// resumed_schedule continuing the fresh schedule from any checkpoint: inside the warm-up, inside the burst, after it.
#include <gtest/gtest.h>

#include <vector>

#include "ipc/control.h"
#include "ipc/limiter.h"
#include "tests/ipc/pattern.h"

namespace rcac::ipc {
namespace {

class LimiterSchedule : public ::testing::Test {
 protected:
  std::string run = testing::unique_run("limsched");
  void TearDown() override { Segment::remove(run, SegmentKind::kControl); }
  Control make(LimiterParams p) {
    ControlConfig c;
    c.run_id = run;
    c.limiter = p;
    return Control::create(c);
  }
};

TEST_F(LimiterSchedule, AFreshRunWaitsBurstsAndThenKeepsTheRatio) {
  Control control = make({0.5, 100, 4});
  ReplayRatioLimiter lim(control.block());
  EXPECT_EQ(control.block().agent_steps.load(), 0u);
  EXPECT_EQ(lim.allowed_updates(0), 0u);
  EXPECT_EQ(lim.allowed_updates(99), 0u);
  EXPECT_EQ(lim.allowed_updates(100), 100u);  // the burst
  EXPECT_EQ(lim.allowed_updates(103), 101u);  // 100 + ⌊0.5·3⌋
  EXPECT_EQ(lim.allowed_steps(0), 104u);      // init_steps + slack
  EXPECT_EQ(lim.allowed_steps(99), 104u);
  EXPECT_EQ(lim.allowed_steps(100), 104u);
  EXPECT_EQ(lim.allowed_steps(110), 124u);  // 100 + 10/0.5 + 4
}

TEST_F(LimiterSchedule, AResumedRunStartsFromItsCheckpointRefillsAndDoesNotBurstAgain) {
  LimiterParams p{1.0, 100, 4};
  p.resumed = true, p.origin_steps = 5000, p.origin_updates = 4900, p.refill_steps = 100;
  Control control = make(p);
  ControlBlock& b = control.block();
  ReplayRatioLimiter lim(b);
  EXPECT_EQ(b.agent_steps.load(), 5000u) << "counters continue from the checkpoint";
  EXPECT_EQ(b.updates.load(), 4900u);
  EXPECT_EQ(lim.allowed_updates(5000), 4900u) << "nothing until the replay is refilled";
  EXPECT_EQ(lim.allowed_updates(5099), 4900u);
  EXPECT_EQ(lim.allowed_updates(5100), 4900u) << "no second burst";
  EXPECT_EQ(lim.allowed_updates(5150), 4950u);
  EXPECT_EQ(lim.allowed_steps(4900), 5104u) << "actors may refill while the learner waits";
  EXPECT_EQ(lim.allowed_steps(4950), 5154u);
  // With the replay restored there is no refill: the ratio goes on at once.
  Segment::remove(run, SegmentKind::kControl);
  p.refill_steps = 0;
  Control c2 = make(p);
  ReplayRatioLimiter lim2(c2.block());
  EXPECT_EQ(lim2.allowed_updates(5000), 4900u);
  EXPECT_EQ(lim2.allowed_updates(5010), 4910u);
  EXPECT_EQ(lim2.allowed_steps(4900), 5004u);
}

TEST_F(LimiterSchedule, RatioZeroIsUnlimited) {
  Control control = make({0.0, 100, 4});
  ReplayRatioLimiter lim(control.block());
  EXPECT_GT(lim.allowed_updates(0), 1u << 30);
  EXPECT_GT(lim.allowed_steps(0), 1u << 30);
}

// Resumed from a checkpoint at every point of a fresh run's first 400 agent steps (each update count the fresh
// schedule allows there, one behind it, and inside the burst 37), with the replay restored: the resumed limiter
// allows exactly the fresh one's updates from there on, and its steps once the learner has caught up. Before the fix
// a resume inside the burst (at 100 steps and 37 updates) allowed 37 + 1 per further step instead of the rest of the
// burst.
TEST_F(LimiterSchedule, AResumedScheduleIsTheFreshOneFromTheCheckpointOn) {
  const LimiterParams fresh{1.0, 100, 4};
  Control f = make(fresh);
  ReplayRatioLimiter lf(f.block());
  const std::string fresh_run = run;
  std::vector<uint64_t> points;
  for (uint64_t steps = 0; steps < 400; steps += 7) points.push_back(steps);
  for (uint64_t steps = 100; steps <= 104; ++steps) points.push_back(steps);  // the burst: the actors wait there
  for (uint64_t steps : points) {
    const uint64_t allowed = lf.allowed_updates(steps);
    // Where an uninterrupted run can be: at the allowance, one behind it, or anywhere inside the burst.
    std::vector<uint64_t> counts = {allowed, allowed > 0 ? allowed - 1 : 0};
    if (steps >= 100 && steps <= 104) counts.push_back(37);
    for (uint64_t updates : counts) {
      run = fresh_run + "-r";
      Control r = make(resumed_schedule(fresh, steps, updates, true));
      ReplayRatioLimiter lr(r.block());
      EXPECT_EQ(r.block().agent_steps.load(), steps);
      EXPECT_EQ(r.block().updates.load(), updates);
      for (uint64_t s = steps; s < steps + 300; ++s)
        ASSERT_EQ(lr.allowed_updates(s), lf.allowed_updates(s)) << "resumed at " << steps << "/" << updates << ", s " << s;
      // Once the learner has caught up, the actors' allowance is the fresh one; while it catches up they may take
      // at most `slack` steps past the checkpoint (the fresh schedule may already have held them back).
      for (uint64_t u = updates; u < updates + 300; ++u) {
        if (u >= allowed)
          ASSERT_EQ(lr.allowed_steps(u), lf.allowed_steps(u)) << "resumed at " << steps << "/" << updates << ", u " << u;
        else
          ASSERT_EQ(lr.allowed_steps(u), std::max<uint64_t>(steps, 100) + 4) << "resumed at " << steps << ", u " << u;
      }
      Segment::remove(run, SegmentKind::kControl);
    }
  }
  run = fresh_run;
  // Inside the burst, by hand: the rest of it at once.
  const LimiterParams mid = resumed_schedule(fresh, 100, 37, true);
  EXPECT_EQ(mid.burst_updates, 63u);
  EXPECT_EQ(mid.refill_steps, 0u);
  // Stopped inside the warm-up (no update yet): the rest of the warm-up, then the whole burst.
  const LimiterParams warm = resumed_schedule(fresh, 60, 0, true);
  EXPECT_EQ(warm.refill_steps, 40u);
  EXPECT_EQ(warm.burst_updates, 100u);
  // The replay lost: a refill of init_steps first, then the same updates (the rest of the burst).
  const LimiterParams lost = resumed_schedule(fresh, 100, 37, false);
  EXPECT_EQ(lost.refill_steps, 100u);
  EXPECT_EQ(lost.burst_updates, 63u);
  // A run over N ranks: the node's warm-up (init_steps / N) and the run's burst (burst_updates).
  LimiterParams node{2.0, 50, 4};
  node.burst_updates = 100;
  EXPECT_EQ(resumed_schedule(node, 50, 10, true).burst_updates, 90u);
  EXPECT_EQ(resumed_schedule(node, 60, 110, true).burst_updates, 10u);  // 100 + 2·10 − 110
  // A ratio raised on resume (replay_ratio is resumable) applies from the resume on: a run at 5 000 steps and
  // 5 000 updates resumed at ratio 3 owes no 8 000 updates for the past, only what a slack's worth could be
  // (before the cap: a "rest of the init burst" of 8 000).
  LimiterParams raised{3.0, 100, 4};
  EXPECT_EQ(resumed_schedule(raised, 5000, 5000, true).burst_updates, 15u);  // ⌈3 · (4 + 1)⌉
  LimiterParams lowered{0.5, 100, 4};
  EXPECT_EQ(resumed_schedule(lowered, 5000, 5000, true).burst_updates, 0u);
}

// The phase a status line and rcac-inspect show: the warm-up's agent steps, the burst's updates, then the ratio;
// a resumed run's refill and the rest of its burst by their own names.
TEST_F(LimiterSchedule, ThePhaseIsTheWarmUpThenTheBurstThenTheRatio) {
  Control control = make({1.0, 100, 4});
  const ControlBlock& b = control.block();
  SchedulePhase p = schedule_phase(b, 40, 0);
  EXPECT_EQ(p.kind, SchedulePhase::kWarmup);
  EXPECT_EQ(p.done, 40u);
  EXPECT_EQ(p.total, 100u);
  EXPECT_STREQ(phase_name(p), "warm-up");
  p = schedule_phase(b, 104, 89);
  EXPECT_EQ(p.kind, SchedulePhase::kBurst);
  EXPECT_EQ(p.done, 89u);
  EXPECT_EQ(p.total, 100u);
  EXPECT_STREQ(phase_name(p), "init burst");
  EXPECT_EQ(schedule_phase(b, 150, 100).kind, SchedulePhase::kRatio);
  Segment::remove(run, SegmentKind::kControl);
  Control resumed = make(resumed_schedule({1.0, 100, 4}, 100, 37, false));
  p = schedule_phase(resumed.block(), 150, 37);
  EXPECT_STREQ(phase_name(p), "refill");
  EXPECT_EQ(p.done, 50u);
  p = schedule_phase(resumed.block(), 200, 40);
  EXPECT_STREQ(phase_name(p), "rest of the init burst");
  EXPECT_EQ(p.done, 3u);
  EXPECT_EQ(p.total, 63u);
}

}  // namespace
}  // namespace rcac::ipc
