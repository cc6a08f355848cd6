// ball_in_cup.cpp — follows dm_control suite/ball_in_cup.py, catch: rejection-sampled ball start, sparse
// in-cup reward, 8-dim observation [qpos(4), qvel(4)]. Never touches stepping.
#include <cmath>
#include <memory>

#include "actor/mujoco_runtime.h"
#include "actor/tasks/domains.h"

namespace rcac {
namespace {

class BallInCupCatch final : public Task {
 public:
  BallInCupCatch() {
    info_ = {"ball_in_cup_catch", "ball_in_cup", 0.02, 20.0,
             {"cup_x", "cup_z", "ball_x", "ball_z", "cup_x_velocity", "cup_z_velocity", "ball_x_velocity",
              "ball_z_velocity"}};
  }
  const TaskInfo& info() const override { return info_; }
  void bind(const mjModel* m) override {
    ball_x_ = m->jnt_qposadr[object_id(m, mjOBJ_JOINT, "ball_x")];
    ball_z_ = m->jnt_qposadr[object_id(m, mjOBJ_JOINT, "ball_z")];
    target_site_ = object_id(m, mjOBJ_SITE, "target");
    ball_body_ = object_id(m, mjOBJ_BODY, "ball");
    ball_geom_ = object_id(m, mjOBJ_GEOM, "ball");
  }
  void initialize_episode(mjModel* m, mjData* d, NumpyRandomState& random) override {
    // Find a collision-free random initial position of the ball (no attempt cap upstream either).
    do {
      d->qpos[ball_x_] = random.uniform(-0.2, 0.2);
      d->qpos[ball_z_] = random.uniform(0.2, 0.5);
      forward_without_actuation(m, d);  // physics.after_reset()
    } while (d->ncon > 0);
  }
  double reward(const mjModel* m, const mjData* d) const override {
    // float(all(|ball_to_target| < target_size - ball_size)), over x and z
    const double ball = m->geom_size[3 * ball_geom_];
    const double dx = std::abs(d->site_xpos[3 * target_site_ + 0] - d->xpos[3 * ball_body_ + 0]);
    const double dz = std::abs(d->site_xpos[3 * target_site_ + 2] - d->xpos[3 * ball_body_ + 2]);
    const bool in_x = dx < m->site_size[3 * target_site_ + 0] - ball;
    const bool in_z = dz < m->site_size[3 * target_site_ + 2] - ball;
    return (in_x && in_z) ? 1.0 : 0.0;
  }
  void observation(const mjModel* m, const mjData* d, double* out) const override {
    for (int i = 0; i < 4; ++i) out[i] = d->qpos[i];
    for (int i = 0; i < 4; ++i) out[4 + i] = d->qvel[i];
  }

 private:
  TaskInfo info_;
  int ball_x_ = -1, ball_z_ = -1, target_site_ = -1, ball_body_ = -1, ball_geom_ = -1;
};

}  // namespace

std::unique_ptr<Task> make_ball_in_cup_catch() { return std::make_unique<BallInCupCatch>(); }

}  // namespace rcac
