// environment_test.cpp — Environment semantics: bit-identical trajectories from one seed, 1000-step episodes,
// action validation, the one-sub-step lag of touch sensors (mj_step1, not mj_forward), and the sub-step counts.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "actor/environment.h"
#include "actor/tasks/registry.h"
#include "common/numpy_random.h"

namespace rcac {
namespace {

// Steps up to `n` random actions from `policy` (stopping at the episode's end), appending each reward and
// observation to `out`.
void run_steps(Environment& env, NumpyRandomState& policy, int n, std::vector<double>& out) {
  std::vector<double> a(env.action_size());
  for (int i = 0; i < n && !env.episode_over(); ++i) {
    for (auto& v : a) v = policy.uniform(-1, 1);
    out.push_back(env.step(a).reward);
    for (double v : env.observation()) out.push_back(v);
  }
}

std::vector<double> trajectory(const std::string& task, uint32_t seed, int episodes) {
  Environment env(task, seed);
  NumpyRandomState policy(1234);
  std::vector<double> out;
  for (int e = 0; e < episodes; ++e) {
    env.reset();
    for (double v : env.observation()) out.push_back(v);
    run_steps(env, policy, std::numeric_limits<int>::max(), out);
  }
  return out;
}

TEST(Environment, SameSeedGivesTheSameTrajectoryBitForBit) {
  for (const auto& task : task_names()) {
    const auto a = trajectory(task, 17, 2), b = trajectory(task, 17, 2);
    ASSERT_EQ(a.size(), b.size()) << task;
    EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * sizeof(double))) << task;
    const auto other = trajectory(task, 18, 1);
    const size_t n_obs = Environment(task, 0).observation_size();
    EXPECT_NE(std::vector<double>(other.begin(), other.begin() + n_obs), std::vector<double>(a.begin(), a.begin() + n_obs))
        << task << ": the seed does not change the initial state";
  }
}

TEST(Environment, ASnapshotMidEpisodeContinuesBitForBitInAnotherEnvironment) {
  for (const auto& task : task_names()) {
    Environment env(task, 21);
    NumpyRandomState policy(5);
    std::vector<double> before;
    env.reset();
    env.reset();  // the second episode: the task's per-episode model edits (reacher's target, finger's) are in place
    run_steps(env, policy, 337, before);
    const std::string snap = env.snapshot();
    NumpyRandomState policy_copy = policy;
    std::vector<double> uninterrupted, restored;
    run_steps(env, policy, 1000, uninterrupted);  // to the episode's end
    Environment other(task, 99);                   // another seed: another episode in its model, unless restored
    other.reset();
    other.restore(snap);
    EXPECT_EQ(other.step_count(), 337) << task;
    run_steps(other, policy_copy, 1000, restored);
    ASSERT_EQ(uninterrupted.size(), restored.size()) << task;
    EXPECT_EQ(0, std::memcmp(uninterrupted.data(), restored.data(), restored.size() * sizeof(double))) << task;
    EXPECT_TRUE(other.episode_over()) << task;
  }
}

TEST(Environment, ASnapshotOfAnotherTaskIsRefusedAndChangesNothing) {
  Environment hard("reacher_hard", 1), easy("reacher_easy", 2), cart("cartpole_swingup", 3);
  hard.reset(), easy.reset(), cart.reset();
  const std::vector<double> obs(easy.observation().begin(), easy.observation().end());
  for (const std::string& snap : {hard.snapshot(), cart.snapshot(), std::string("RCACENV1"), std::string(200, 'x')}) {
    try {
      easy.restore(snap);
      ADD_FAILURE() << "a foreign snapshot was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("reacher_easy"), std::string::npos) << e.what();
    }
  }
  EXPECT_NE(std::string(hard.snapshot()).find("reacher_hard"), std::string::npos);
  EXPECT_EQ(std::vector<double>(easy.observation().begin(), easy.observation().end()), obs);
}

TEST(Environment, EveryEpisodeLastsOneThousandControlSteps) {
  for (const auto& task : task_names()) {
    Environment env(task, 0);
    EXPECT_EQ(env.episode_steps(), 1000) << task;
    std::vector<double> a(env.action_size(), 0.0);
    for (int e = 0; e < 2; ++e) {
      const TimeStep first = env.reset();
      EXPECT_TRUE(first.first);
      int n = 0;
      TimeStep ts;
      do {
        ts = env.step(a);
        ++n;
        EXPECT_EQ(ts.discount, 1.0);
      } while (!ts.last);
      EXPECT_EQ(n, 1000) << task;
    }
  }
}

TEST(Environment, SubStepsFollowTheControlTimestep) {
  EXPECT_EQ(Environment("cartpole_swingup", 0).n_sub_steps(), 1);
  EXPECT_EQ(Environment("reacher_easy", 0).n_sub_steps(), 1);
  EXPECT_EQ(Environment("ball_in_cup_catch", 0).n_sub_steps(), 10);
  EXPECT_EQ(Environment("finger_spin", 0).n_sub_steps(), 2);
}

TEST(Environment, RejectsActionsOfTheWrongSizeOrNotFinite) {
  Environment env("reacher_easy", 0);
  env.reset();
  EXPECT_THROW(env.step(std::vector<double>{0.1}), std::invalid_argument);
  EXPECT_THROW(env.step(std::vector<double>{0.1, std::numeric_limits<double>::quiet_NaN()}), std::invalid_argument);
  EXPECT_THROW(env.step(std::vector<double>{std::numeric_limits<double>::infinity(), 0}), std::invalid_argument);
  EXPECT_NO_THROW(env.step(std::vector<double>{0.1, -0.2}));
}

TEST(Environment, RefusesToStepPastTheLastStepWithoutAReset) {
  Environment env("cartpole_swingup", 0);
  std::vector<double> a(1, 0.0);
  EXPECT_THROW(env.step(a), std::logic_error);  // never reset
  env.reset();
  while (!env.step(a).last) {
  }
  EXPECT_THROW(env.step(a), std::logic_error);
}

TEST(Environment, UnknownTaskListsTheValidOnes) {
  try {
    Environment env("cartpole_balance", 0);
    FAIL() << "no exception";
  } catch (const UnknownTask& e) {
    EXPECT_NE(std::string(e.what()).find("cartpole_swingup"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("finger_turn_hard"), std::string::npos);
  }
}

TEST(Environment, TouchSensorsLagOneSubStepLikeDmControl) {
  // Start from a state where the fingertip presses on the spinner and push on. After step(), the touch sensors
  // must hold what MuJoCo computed during the last mj_step (one sub-step before the final state), which a fresh
  // mj_forward at the final state does not reproduce.
  Environment env("finger_spin", 3);
  const mjModel* m = env.model();
  const int top = m->sensor_adr[mj_name2id(m, mjOBJ_SENSOR, "touchtop")];
  const int bottom = m->sensor_adr[mj_name2id(m, mjOBJ_SENSOR, "touchbottom")];
  NumpyRandomState search(8);
  int pressing_states = 0, lagging_steps = 0;
  for (int attempt = 0; attempt < 20000 && lagging_steps < 3; ++attempt) {
    env.reset();
    mjData* d = env.data();
    for (int j = 0; j < 3; ++j) d->qpos[j] = search.uniform(m->jnt_range[2 * j], m->jnt_range[2 * j + 1]);
    d->qpos[2] = search.uniform(-3.14159, 3.14159);
    mj_forward(m, d);
    if (d->ncon == 0 || d->sensordata[top] + d->sensordata[bottom] <= 0) continue;
    ++pressing_states;
    env.step(std::vector<double>{search.uniform(-1, 1), search.uniform(-1, 1)});
    const double lagged = d->sensordata[top] + d->sensordata[bottom];
    DataPtr fresh(mj_copyData(nullptr, m, d));
    mj_forward(m, fresh.get());
    const double now = fresh->sensordata[top] + fresh->sensordata[bottom];
    if (std::abs(now - lagged) > 1e-9 * (1 + std::abs(now))) ++lagging_steps;
  }
  EXPECT_GT(pressing_states, 0) << "no pressing state found";
  EXPECT_GE(lagging_steps, 3) << "touch values equal a fresh mj_forward: sensors are not lagging one sub-step";
}

}  // namespace
}  // namespace rcac
