// limiter_test.cpp — the replay-ratio limiter's schedule worked by hand: SAC-AE's (wait, burst, ratio) for a fresh
// run, and a resumed run's (the checkpoint's counters as origin, a refill of the replay first, no second burst).
#include <gtest/gtest.h>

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

}  // namespace
}  // namespace rcac::ipc
