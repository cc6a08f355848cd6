// rewards_test.cpp — each task's reward (and key observation entries) on hand-built states, computed
// by hand from dmc-tasks.md §3. States are set after a reset, then mj_forward fills the derived quantities.
#include <gtest/gtest.h>

#include <cmath>

#include "actor/environment.h"

namespace rcac {
namespace {

constexpr double kPi = 3.14159265358979323846;

double reward_now(Environment& env) {
  mj_forward(env.model(), env.data());
  return env.task().reward(env.model(), env.data());
}

TEST(CartpoleReward, IsOneUprightCentredStillAndUnactuated) {
  Environment env("cartpole_swingup", 0);
  env.reset();
  mjData* d = env.data();
  d->qpos[0] = 0, d->qpos[1] = 0, d->qvel[0] = 0.7, d->qvel[1] = 0, d->ctrl[0] = 0;  // cart velocity is not rewarded
  EXPECT_NEAR(reward_now(env), 1.0, 1e-15);
}

TEST(CartpoleReward, IsZeroHangingDown) {
  Environment env("cartpole_swingup", 0);
  env.reset();
  env.data()->qpos[0] = 0, env.data()->qpos[1] = kPi, env.data()->qvel[1] = 0;
  EXPECT_NEAR(reward_now(env), 0.0, 1e-15);
}

TEST(CartpoleReward, MultipliesTheFourTermsOfTheSpec) {
  Environment env("cartpole_swingup", 0);
  env.reset();
  mjData* d = env.data();
  d->qpos[0] = 1.0, d->qpos[1] = kPi / 3, d->qvel[1] = 2.5, d->ctrl[0] = 0.5;
  const double upright = (std::cos(kPi / 3) + 1) / 2;
  const double centered = (1 + std::pow(0.1, 0.25)) / 2;        // x/2 = 0.5
  const double small_control = (4 + (1 - 0.25)) / 5;            // u = 0.5
  const double small_velocity = (1 + std::pow(0.1, 0.25)) / 2;  // ω/5 = 0.5
  EXPECT_NEAR(reward_now(env), upright * centered * small_control * small_velocity, 1e-14);
  d->ctrl[0] = 1.5;  // |u| >= 1: small_control = 0.8 (the action as sent, unclipped)
  EXPECT_NEAR(reward_now(env), upright * centered * 0.8 * small_velocity, 1e-14);
  double obs[5];
  env.task().observation(env.model(), d, obs);
  EXPECT_NEAR(obs[1], std::cos(kPi / 3), 1e-14);
  EXPECT_NEAR(obs[2], std::sin(kPi / 3), 1e-14);
}

// Puts reacher's target `dist` away from the fingertip along x.
double reacher_reward_at(const char* task, double dist) {
  Environment env(task, 0);
  env.reset();
  mjModel* m = env.model();
  mj_forward(m, env.data());
  const int target = mj_name2id(m, mjOBJ_GEOM, "target"), finger = mj_name2id(m, mjOBJ_GEOM, "finger");
  m->geom_pos[3 * target + 0] = env.data()->geom_xpos[3 * finger + 0] + dist;
  m->geom_pos[3 * target + 1] = env.data()->geom_xpos[3 * finger + 1];
  return reward_now(env);
}

TEST(ReacherReward, IsOneWithinTargetPlusFingerRadius) {
  EXPECT_EQ(reacher_reward_at("reacher_easy", 0.0), 1.0);
  EXPECT_EQ(reacher_reward_at("reacher_easy", 0.059), 1.0);  // threshold 0.05 + 0.01
  EXPECT_EQ(reacher_reward_at("reacher_easy", 0.061), 0.0);
  EXPECT_EQ(reacher_reward_at("reacher_hard", 0.024), 1.0);  // threshold 0.015 + 0.01
  EXPECT_EQ(reacher_reward_at("reacher_hard", 0.03), 0.0);
}

TEST(BallInCupReward, IsOneOnlyWithTheBallInsideTheCup) {
  Environment env("ball_in_cup_catch", 0);
  env.reset();
  mjData* d = env.data();
  for (int i = 0; i < 4; ++i) d->qpos[i] = 0;
  d->qpos[3] = 0.35;  // ball world z = 0.2 + 0.35 = 0.55, the target site's centre
  EXPECT_EQ(reward_now(env), 1.0);
  d->qpos[2] = 0.024;  // |Δx| < 0.05 − 0.025
  EXPECT_EQ(reward_now(env), 1.0);
  d->qpos[2] = 0.026;
  EXPECT_EQ(reward_now(env), 0.0);
  d->qpos[2] = 0.0, d->qpos[3] = 0.35 + 0.03;
  EXPECT_EQ(reward_now(env), 0.0);
}

TEST(FingerSpinReward, IsOneAtFifteenRadiansPerSecondClockwise) {
  Environment env("finger_spin", 0);
  env.reset();
  env.data()->qvel[2] = -16;
  EXPECT_EQ(reward_now(env), 1.0);
  env.data()->qvel[2] = -15;
  EXPECT_EQ(reward_now(env), 1.0);
  env.data()->qvel[2] = -14.9;
  EXPECT_EQ(reward_now(env), 0.0);
  env.data()->qvel[2] = 16;
  EXPECT_EQ(reward_now(env), 0.0);
}

TEST(FingerSpinEpisode, HidesTargetAndTipAndLowersHingeDamping) {
  Environment env("finger_spin", 0);
  env.reset();
  const mjModel* m = env.model();
  EXPECT_EQ(m->site_rgba[4 * mj_name2id(m, mjOBJ_SITE, "target") + 3], 0.0f);
  EXPECT_EQ(m->site_rgba[4 * mj_name2id(m, mjOBJ_SITE, "tip") + 3], 0.0f);
  EXPECT_EQ(m->dof_damping[2], 0.03);
}

TEST(FingerTurnReward, IsOneWhenTheTipCentreIsInsideTheTarget) {
  Environment env("finger_turn_hard", 0);
  env.reset();
  mjModel* m = env.model();
  mjData* d = env.data();
  const int target = mj_name2id(m, mjOBJ_SITE, "target");
  m->site_pos[3 * target + 0] = 0.2, m->site_pos[3 * target + 2] = 0.4 + 0.13;
  d->qpos[2] = 0;  // tip straight above the hinge: (0.2, 0.53)
  EXPECT_EQ(reward_now(env), 1.0);
  double obs[12];
  env.task().observation(m, d, obs);
  EXPECT_NEAR(obs[11], -0.03, 1e-12);  // dist_to_target = 0 − radius
  EXPECT_NEAR(obs[9], 0.0, 1e-12);     // target relative to the hinge
  EXPECT_NEAR(obs[10], 0.13, 1e-12);
  d->qpos[2] = 0.25;  // tip moves by ≈ 0.032 > 0.03
  EXPECT_EQ(reward_now(env), 0.0);
  d->qpos[2] = kPi;
  EXPECT_EQ(reward_now(env), 0.0);
  env.task().observation(m, d, obs);
  EXPECT_NEAR(obs[11], 0.26 - 0.03, 1e-12);
}

}  // namespace
}  // namespace rcac
