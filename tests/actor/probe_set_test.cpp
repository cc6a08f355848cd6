// probe_set_test.cpp — the probe set is a function of the task alone (same bytes for two runs of a task whatever
// their seed or mode), differs between tasks, holds distinct rendered states, each stacked as after a reset, and
// only states an episode can reach: inside every limited joint's range (read from the model), ball_in_cup's ball
// within its string, and no contact deeper than its margin.
#include "actor/probe_set.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <cstring>
#include <set>
#include <string>

#include "actor/environment.h"
#include "common/coverage.h"
#include "common/numpy_random.h"

namespace rcac {
namespace {

TrainConfig cfg(const std::string& task, int64_t seed, const std::string& mode) {
  TrainConfig c;
  c.task = task, c.seed = seed, c.mode = mode;
  c.image_size = 64;
  return c;
}

TEST(ProbeSet, IsTheSameBytesForEveryRunOfATask) {
  const auto a = make_probe_set(cfg("cartpole_swingup", 1, "rcac"), 16);
  const auto b = make_probe_set(cfg("cartpole_swingup", 7, "sac_ae"), 16);
  ASSERT_EQ(a.size(), 16u * 9 * 64 * 64);
  EXPECT_EQ(a, b);
  const auto other = make_probe_set(cfg("reacher_hard", 1, "rcac"), 16);
  EXPECT_NE(a, other);
}

TEST(ProbeSet, HoldsDistinctStatesEachStackedAsAfterAReset) {
  const int n = 12;
  const auto p = make_probe_set(cfg("finger_turn_hard", 1, "rcac"), n);
  const size_t fb = 3 * 64 * 64;
  std::set<std::string> frames;
  for (int i = 0; i < n; ++i) {
    const uint8_t* o = p.data() + i * 3 * fb;
    EXPECT_EQ(std::memcmp(o, o + 2 * fb, fb), 0) << i;
    EXPECT_EQ(std::memcmp(o + fb, o + 2 * fb, fb), 0) << i;
    frames.insert(std::string(reinterpret_cast<const char*>(o), fb));
  }
  EXPECT_EQ(frames.size(), static_cast<size_t>(n));
}

// Every task's coverage range of a joint coordinate lies inside the joint's limits where the model limits it, and
// every probe state is reachable (coverage_reachable).
TEST(ProbeSet, EveryTasksRangesLieInsideItsJointLimits) {
  for (const char* task : {"cartpole_swingup", "reacher_easy", "reacher_hard", "ball_in_cup_catch", "finger_spin",
                           "finger_turn_easy", "finger_turn_hard"}) {
    const CoverageSpec& spec = coverage_spec(task);
    Environment env(task, 1);
    const mjModel* m = env.model();
    for (const CoverageAxis& a : spec.axes) {
      if (a.minus >= 0) continue;  // a relative coordinate: no one joint's limit (ball_in_cup: below)
      for (int j = 0; j < m->njnt; ++j)
        if (m->jnt_qposadr[j] == a.qpos && m->jnt_limited[j]) {
          EXPECT_GE(a.lo, m->jnt_range[2 * j] - 1e-9) << task << " " << a.name;
          EXPECT_LE(a.hi, m->jnt_range[2 * j + 1] + 1e-9) << task << " " << a.name;
        }
    }
    // Every probe state inside the model's own joint limits, read from the model here (not coverage_reachable,
    // which the generator rejects by).
    for (const auto& v : probe_coordinates(task, 64))
      for (size_t k = 0; k < spec.axes.size(); ++k) {
        const CoverageAxis& a = spec.axes[k];
        if (a.minus >= 0) continue;
        for (int j = 0; j < m->njnt; ++j)
          if (m->jnt_qposadr[j] == a.qpos && m->jnt_limited[j]) {
            EXPECT_GE(v[k], m->jnt_range[2 * j]) << task << " " << a.name;
            EXPECT_LE(v[k], m->jnt_range[2 * j + 1]) << task << " " << a.name;
          }
      }
  }
}

// No probe state, set in a fresh model of the task, has a contact deeper than its margin: each contact's distance
// read from MuJoCo's contact list here. And the check sees one: ball_in_cup's ball set at the cup's wall.
TEST(ProbeSet, NoProbeStatePenetratesAndAPenetratingStateIsSeen) {
  int rejected_somewhere = 0;
  for (const char* task : {"cartpole_swingup", "reacher_hard", "ball_in_cup_catch", "finger_spin", "finger_turn_hard"}) {
    const CoverageSpec& spec = coverage_spec(task);
    Environment env(task, probe_seed(task));
    mjModel* m = env.model();
    mjData* d = env.data();
    const auto coords = probe_coordinates(task, 128);
    // The draws of the reachable-only generator (before contacts were checked): where they differ, some state was
    // rejected for a contact.
    NumpyRandomState draws(probe_seed(task) ^ 0x9B0BEu);
    bool same_as_reachable_only = true;
    for (const auto& v : coords) {
      std::vector<double> w(spec.axes.size());
      do {
        for (size_t k = 0; k < spec.axes.size(); ++k) w[k] = draws.uniform(spec.axes[k].lo, spec.axes[k].hi);
      } while (!coverage_reachable(spec, w.data()));
      same_as_reachable_only = same_as_reachable_only && w == v;
      env.reset();
      for (size_t k = 0; k < spec.axes.size(); ++k) {
        const CoverageAxis& a = spec.axes[k];
        d->qpos[a.qpos] = v[k] - a.offset + (a.minus >= 0 ? d->qpos[a.minus] : 0.0);
      }
      mj_forward(m, d);
      for (int c = 0; c < d->ncon; ++c)
        EXPECT_GE(d->contact[c].dist, -d->contact[c].includemargin - 1e-12) << task;
    }
    rejected_somewhere += !same_as_reachable_only;
    // cartpole's and reacher's draws never penetrate: their probe bytes are those of the runs made before the check
    // (docs/diagnostics.md says so; the reacher_hard grid's probe errors compare across it).
    if (std::string(task) == "cartpole_swingup" || std::string(task) == "reacher_hard")
      EXPECT_TRUE(same_as_reachable_only) << task;
  }
  EXPECT_GT(rejected_somewhere, 0) << "no task's draws ever penetrated: the check was not exercised";
  // Ball positions over the coverage square on a 1 cm grid: some lie inside the cup's walls, and the check sees it.
  const CoverageSpec& spec = coverage_spec("ball_in_cup_catch");
  Environment env("ball_in_cup_catch", 1);
  mjModel* m = env.model();
  mjData* d = env.data();
  env.reset();
  double worst = 0;
  for (double x = -0.3; x <= 0.3; x += 0.01)
    for (double z = -0.3; z <= 0.3; z += 0.01) {
      const double v[2] = {x, z};
      for (size_t k = 0; k < 2; ++k)
        d->qpos[spec.axes[k].qpos] = v[k] - spec.axes[k].offset + d->qpos[spec.axes[k].minus];
      mj_forward(m, d);
      worst = std::max(worst, deepest_penetration(m, d));
    }
  EXPECT_GT(worst, 0.005) << "no ball position inside the cup's walls was found penetrating";
}

// ball_in_cup: the ball hangs on a 0.3 m string from the cup's anchor, so the square of ball positions the grid spans
// is 21 % out of reach (1 − π/4). Every probe state, set in the model, keeps the string no longer than its length.
TEST(ProbeSet, BallInCupsProbeStatesKeepTheBallWithinItsString) {
  const CoverageSpec& spec = coverage_spec("ball_in_cup_catch");
  Environment env("ball_in_cup_catch", 1);
  mjModel* m = env.model();
  mjData* d = env.data();
  ASSERT_EQ(m->ntendon, 1);
  const double length = m->tendon_range[1];
  EXPECT_DOUBLE_EQ(length, 0.3);
  const auto coords = probe_coordinates("ball_in_cup_catch", 256);
  ASSERT_EQ(coords.size(), 256u);
  double longest = 0;
  for (const auto& v : coords) {
    env.reset();
    for (size_t k = 0; k < spec.axes.size(); ++k)
      d->qpos[spec.axes[k].qpos] = v[k] - spec.axes[k].offset + d->qpos[spec.axes[k].minus];
    mj_forward(m, d);
    longest = std::max(longest, d->ten_length[0]);
  }
  EXPECT_LE(longest, length + 1e-6);
  EXPECT_GT(longest, 0.9 * length);  // the draws reach out to the string's length
}

TEST(ProbeSet, AStateModeConfigIsRefused) {
  EXPECT_THROW(make_probe_set(cfg("cartpole_swingup", 1, "state"), 4), std::invalid_argument);
}

}  // namespace
}  // namespace rcac
