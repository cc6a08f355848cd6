// pixel_env_test.cpp — the action-repeat and frame-stack wrapper: rewards summed over the repeat, one frame
// per agent step rendered after the last sub-step, the first frame repeated after a reset, oldest frame first.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "actor/environment.h"
#include "actor/pixel_env.h"

namespace rcac {
namespace {

std::vector<uint8_t> slot(const PixelEnv& env, int k) {
  const auto s = env.stacked();
  const int fb = env.frame_bytes();
  return std::vector<uint8_t>(s.begin() + k * fb, s.begin() + (k + 1) * fb);
}

TEST(PixelEnv, ResetRepeatsTheFirstFrameAndStepsShiftTheStack) {
  PixelEnvOptions o;
  o.action_repeat = 2;
  o.size = 64;
  o.quality = RenderQuality::kFast;
  PixelEnv env("reacher_easy", 3, o);
  env.reset();
  ASSERT_EQ(env.stacked().size(), 3u * 3 * 64 * 64);
  const auto f0 = slot(env, 2);
  EXPECT_EQ(slot(env, 0), f0);
  EXPECT_EQ(slot(env, 1), f0);
  const std::vector<double> a = {1.0, -1.0};
  env.step(a);
  const auto f1 = slot(env, 2);
  EXPECT_NE(f1, f0);
  EXPECT_EQ(slot(env, 0), f0);
  EXPECT_EQ(slot(env, 1), f0);
  env.step(a);
  EXPECT_EQ(slot(env, 0), f0);
  EXPECT_EQ(slot(env, 1), f1);
  EXPECT_NE(slot(env, 2), f1);
}

TEST(PixelEnv, FrameIsRenderedFromTheStateAfterTheLastSubStep) {
  PixelEnvOptions o;
  o.action_repeat = 4;
  o.quality = RenderQuality::kFast;
  PixelEnv env("cartpole_swingup", 1, o);
  env.reset();
  env.step(std::vector<double>{1.0});
  Renderer again(env.env().model(), 84, 84, RenderQuality::kFast);
  std::vector<uint8_t> expected(3 * 84 * 84);
  again.render(env.env().model(), env.env().data(), expected.data());
  const auto f = env.frame();
  EXPECT_EQ(std::vector<uint8_t>(f.begin(), f.end()), expected);
  EXPECT_EQ(env.env().step_count(), 4);
}

TEST(PixelEnv, RewardIsTheSumOverTheActionRepeatAndEpisodesEndOnTime) {
  PixelEnvOptions o;
  o.action_repeat = 8;
  o.pixels = false;
  PixelEnv wrapped("cartpole_swingup", 5, o);
  Environment plain("cartpole_swingup", 5);
  wrapped.reset();
  plain.reset();
  EXPECT_EQ(wrapped.agent_steps_per_episode(), 125);
  int steps = 0;
  bool last = false;
  while (!last) {
    const std::vector<double> a = {steps % 3 ? 0.7 : -0.4};
    const AgentStep s = wrapped.step(a);
    double sum = 0;
    for (int r = 0; r < 8; ++r) sum += plain.step(a).reward;
    ASSERT_EQ(s.reward, sum) << "agent step " << steps;
    last = s.last;
    ++steps;
  }
  EXPECT_EQ(steps, 125);
  EXPECT_TRUE(plain.episode_over());
}

TEST(PixelEnv, StopsRepeatingAtTheEpisodesLastPhysicsStep) {
  PixelEnvOptions o;
  o.action_repeat = 3;  // 1000 is not a multiple of 3: the 334th agent step holds one control step
  o.pixels = false;
  PixelEnv env("reacher_easy", 0, o);
  env.reset();
  EXPECT_EQ(env.agent_steps_per_episode(), 334);
  const std::vector<double> a = {0.0, 0.0};
  int n = 0;
  while (!env.step(a).last) ++n;
  EXPECT_EQ(n + 1, 334);
  EXPECT_EQ(env.env().step_count(), 1000);
}

TEST(PixelEnv, ASnapshotMidEpisodeContinuesFramesAndRewardsBitForBit) {
  PixelEnvOptions o;
  o.action_repeat = 4;
  o.size = 32;
  o.quality = RenderQuality::kFast;
  PixelEnv a("reacher_hard", 3, o), b("reacher_hard", 8, o);
  a.reset();
  b.reset();
  std::vector<double> act = {0.7, -0.4};
  for (int i = 0; i < 10; ++i) a.step(act);
  const std::string snap = a.snapshot();
  const std::vector<uint8_t> stack_at_snap(a.stacked().begin(), a.stacked().end());
  ASSERT_NE(std::vector<uint8_t>(b.stacked().begin(), b.stacked().end()), stack_at_snap);
  b.restore(snap);
  EXPECT_EQ(std::vector<uint8_t>(b.stacked().begin(), b.stacked().end()), stack_at_snap);
  for (int i = 0; i < 20; ++i) {
    act = {std::sin(i * 0.7), std::cos(i * 0.3)};
    const AgentStep sa = a.step(act), sb = b.step(act);
    ASSERT_EQ(sa.reward, sb.reward) << i;
    ASSERT_EQ(std::vector<uint8_t>(a.stacked().begin(), a.stacked().end()),
              std::vector<uint8_t>(b.stacked().begin(), b.stacked().end()))
        << "step " << i << ": the frames after a restore differ";
  }
  PixelEnvOptions two = o;
  two.frame_stack = 2;
  PixelEnv c("reacher_hard", 3, two);
  c.reset();
  EXPECT_THROW(c.restore(snap), std::invalid_argument);
}

// State mode keeps no frames: the snapshot is the simulation's alone (an empty frame stack is copied as nothing;
// the sanitizer build caught a null pointer handed to memcpy here).
TEST(PixelEnv, AStateModeSnapshotMidEpisodeContinuesStatesAndRewardsBitForBit) {
  PixelEnvOptions o;
  o.action_repeat = 8;
  o.pixels = false;
  PixelEnv a("cartpole_swingup", 3, o), b("cartpole_swingup", 8, o);
  a.reset();
  b.reset();
  ASSERT_TRUE(a.stacked().empty());
  std::vector<double> act = {0.7};
  for (int i = 0; i < 10; ++i) a.step(act);
  b.restore(a.snapshot());
  for (int i = 0; i < 20; ++i) {
    act = {std::sin(i * 0.7)};
    const AgentStep sa = a.step(act), sb = b.step(act);
    ASSERT_EQ(sa.reward, sb.reward) << i;
    const auto xa = a.state(), xb = b.state();
    ASSERT_EQ(std::vector<double>(xa.begin(), xa.end()), std::vector<double>(xb.begin(), xb.end())) << i;
  }
}

}  // namespace
}  // namespace rcac
