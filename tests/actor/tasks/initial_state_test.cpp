// initial_state_test.cpp — seed k gives dm_control's initial states, episode after episode: the expected
// values are numpy 1.24.2 RandomState(k) draws in the order of the upstream initialize_episode, e.g. cartpole:
//   s = .01*rs.randn(); h = np.pi + .01*rs.randn(); rs.randn(0); v = .01*rs.randn(2)
// For rejection-sampled tasks the accepted candidate must be the first that does not touch, and every
// candidate before it must touch.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <vector>

#include "actor/environment.h"
#include "actor/mujoco_runtime.h"

namespace rcac {
namespace {

constexpr double kTol = 1e-15;  // same double expressions as numpy: equal up to the last bit

TEST(InitialState, CartpoleMatchesNumpyDrawsAcrossEpisodes) {
  const struct {
    uint32_t seed;
    std::array<double, 4> ep[3];  // slider, hinge, slider velocity, hinge velocity
  } cases[] = {
      {0,
       {{0.017640523459676642, 3.1455942256734652, 0.009787379841057393, 0.022408931992014578},
        {0.018675579901499675, 3.131819874791029, 0.009500884175255894, -0.001513572082976979},
        {-0.0010321885179355784, 3.145698638609177, 0.0014404357116087798, 0.014542735069629751}}},
      {3,
       {{0.017886284734303187, 3.145957752094913, 0.0009649746807200863, -0.01863492703364491},
        {-0.0027738820251439907, 3.138045063797103, -0.0008274148148245977, -0.0062700067682384735},
        {-0.0004381816897592824, 3.136820473286198, -0.013138647533626821, 0.008846223804995846}}},
  };
  for (const auto& c : cases) {
    Environment env("cartpole_swingup", c.seed);
    for (int e = 0; e < 3; ++e) {
      env.reset();
      const mjData* d = env.data();
      EXPECT_NEAR(d->qpos[0], c.ep[e][0], kTol) << "seed " << c.seed << " episode " << e;
      EXPECT_NEAR(d->qpos[1], c.ep[e][1], kTol);
      EXPECT_NEAR(d->qvel[0], c.ep[e][2], kTol);
      EXPECT_NEAR(d->qvel[1], c.ep[e][3], kTol);
    }
  }
}

TEST(InitialState, ReacherMatchesNumpyDrawsAcrossEpisodes) {
  const struct {
    uint32_t seed;
    std::array<double, 4> ep[3];  // shoulder, wrist, target x, target y
  } cases[] = {
      {0,
       {{0.3067042906681201, 1.2018441467133076, -0.07926906367797536, -0.10521340769412049},
        {-0.47969104306747123, 0.8148264423328095, 0.0702311418875512, -0.16981610975313577},
        {2.9132790442663943, -0.6509853656364819, -0.12491499533839766, 0.0335199798487615}}},
      {5,
       {{-1.746768422704538, 2.070559803618218, 0.18089051949528953, 0.050441238881495744},
        {-0.07281464829200779, 0.6240954644954608, -0.12712502882127086, 0.0127488859774256},
        {-1.2767401029225438, -1.7440936780619711, 0.07810494452076912, 0.1405181080253596}}},
  };
  for (const char* task : {"reacher_easy", "reacher_hard"}) {
    for (const auto& c : cases) {
      Environment env(task, c.seed);
      const int target = mj_name2id(env.model(), mjOBJ_GEOM, "target");
      for (int e = 0; e < 3; ++e) {
        env.reset();
        EXPECT_NEAR(env.data()->qpos[0], c.ep[e][0], 1e-14) << task << " seed " << c.seed << " episode " << e;
        EXPECT_NEAR(env.data()->qpos[1], c.ep[e][1], 1e-14);
        EXPECT_NEAR(env.model()->geom_pos[3 * target + 0], c.ep[e][2], 1e-14);
        EXPECT_NEAR(env.model()->geom_pos[3 * target + 1], c.ep[e][3], 1e-14);
        EXPECT_EQ(env.data()->qvel[0], 0.0);
      }
      EXPECT_EQ(env.model()->geom_size[3 * target], std::string(task) == "reacher_easy" ? 0.05 : 0.015);
    }
  }
}

// True if the state with these joint values has a contact.
bool touches(Environment& env, const std::vector<std::pair<int, double>>& qpos) {
  mjData* d = env.data();
  mj_resetData(env.model(), d);
  for (auto [i, v] : qpos) d->qpos[i] = v;
  forward_without_actuation(env.model(), d);
  return d->ncon > 0;
}

TEST(InitialState, BallInCupTakesTheFirstCandidateThatDoesNotTouch) {
  // RandomState(2): [(uniform(-.2, .2), uniform(.2, .5)) for _ in range(8)]
  const double cand[8][2] = {{-0.0256020391431985, 0.2077778695483674},   {0.019864991151483657, 0.33059671778548305},
                             {-0.0318528791650044, 0.2991004463011622},   {-0.118140546384863, 0.3857812899051991},
                             {-0.08013813053019075, 0.28004818253086},    {0.048453533107717967, 0.35874262828311176},
                             {-0.1461680218620266, 0.35407343637972394},  {-0.1262240537412339, 0.43560054434500206}};
  Environment env("ball_in_cup_catch", 2);
  env.reset();
  const double got_x = env.data()->qpos[2], got_z = env.data()->qpos[3];
  Environment probe("ball_in_cup_catch", 0);
  int accepted = -1;
  for (int k = 0; k < 8 && accepted < 0; ++k)
    if (!touches(probe, {{2, cand[k][0]}, {3, cand[k][1]}})) accepted = k;
  ASSERT_GE(accepted, 0);
  EXPECT_NEAR(got_x, cand[accepted][0], kTol);
  EXPECT_NEAR(got_z, cand[accepted][1], kTol);
}

TEST(InitialState, FingerTurnDrawsTheTargetThenTheFirstCollisionFreeJoints) {
  // RandomState(4): target_angle = uniform(-pi, pi); then (uniform(±1.919862), uniform(±1.919862), uniform(±pi))
  const double angle = 2.9344350225051805;
  const double cand[6][3] = {{0.18135881747252114, 1.8149776488952458, 1.349728695201951},
                             {0.7592241833705597, -1.090138078286476, 2.99252065643505},
                             {-1.8959397145506491, -0.9484796391195622, -0.40971688550008256},
                             {1.0727534090114164, -1.160805981752256, 2.2807537645226112},
                             {1.8561253530774704, -1.2907531325947006, 0.6115672064087825},
                             {-1.8853580391287468, -0.4355350085201952, -2.864126826430396}};
  Environment env("finger_turn_easy", 4);
  env.reset();
  const mjModel* m = env.model();
  const int target = mj_name2id(m, mjOBJ_SITE, "target");
  EXPECT_NEAR(m->site_pos[3 * target + 0], 0.2 + 0.13 * std::sin(angle), 1e-15);
  EXPECT_NEAR(m->site_pos[3 * target + 2], 0.4 + 0.13 * std::cos(angle), 1e-15);
  EXPECT_EQ(m->site_size[3 * target], 0.07);
  Environment probe("finger_turn_easy", 0);
  int accepted = -1;
  for (int k = 0; k < 6 && accepted < 0; ++k)
    if (!touches(probe, {{0, cand[k][0]}, {1, cand[k][1]}, {2, cand[k][2]}})) accepted = k;
  ASSERT_GE(accepted, 0);
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(env.data()->qpos[j], cand[accepted][j], 1e-14) << "joint " << j;
  for (int j = 0; j < 3; ++j) EXPECT_EQ(env.data()->qvel[j], 0.0);
}

}  // namespace
}  // namespace rcac
