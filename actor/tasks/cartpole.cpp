// cartpole.cpp — follows dm_control suite/cartpole.py, swingup (one pole, smooth reward).
// 5-dim observation [cart x, cos θ, sin θ, cart ẋ, θ̇]. Never touches stepping.
#include <memory>

#include "actor/mujoco_runtime.h"
#include "actor/tasks/domains.h"
#include "actor/tasks/tolerance.h"

namespace rcac {
namespace {

class CartpoleSwingup final : public Task {
 public:
  CartpoleSwingup() {
    info_ = {"cartpole_swingup", "cartpole", 0.0, 10.0,
             {"cart_position", "pole_angle_cosine", "pole_angle_sine", "cart_velocity", "pole_angular_velocity"}};
  }
  const TaskInfo& info() const override { return info_; }
  void bind(const mjModel* m) override {
    pole_ = object_id(m, mjOBJ_BODY, "pole_1");
    slider_qpos_ = m->jnt_qposadr[object_id(m, mjOBJ_JOINT, "slider")];
    hinge_qpos_ = m->jnt_qposadr[object_id(m, mjOBJ_JOINT, "hinge_1")];
    hinge_dof_ = m->jnt_dofadr[object_id(m, mjOBJ_JOINT, "hinge_1")];
  }
  void initialize_episode(mjModel* m, mjData* d, NumpyRandomState& random) override {
    constexpr double kPi = 3.141592653589793;
    d->qpos[slider_qpos_] = 0.01 * random.randn();       // qpos['slider'] = .01*randn()
    d->qpos[hinge_qpos_] = kPi + 0.01 * random.randn();  // qpos['hinge_1'] = pi + .01*randn()
    // qpos[2:] = .1*randn(nv - 2): empty for one pole, no draw.
    for (int i = 0; i < m->nv; ++i) d->qvel[i] = 0.01 * random.randn();  // qvel[:] = .01*randn(nv)
  }
  double reward(const mjModel* m, const mjData* d) const override {
    const double upright = (pole_cos(d) + 1.0) / 2.0;
    const double centered = (1.0 + tolerance(d->qpos[slider_qpos_], 0.0, 0.0, 2.0)) / 2.0;
    const double small_control = (4.0 + tolerance(d->ctrl[0], 0.0, 0.0, 1.0, Sigmoid::kQuadratic, 0.0)) / 5.0;
    const double small_velocity = (1.0 + tolerance(d->qvel[hinge_dof_], 0.0, 0.0, 5.0)) / 2.0;
    return upright * small_control * small_velocity * centered;
  }
  void observation(const mjModel* m, const mjData* d, double* out) const override {
    out[0] = d->qpos[slider_qpos_];
    out[1] = pole_cos(d);
    out[2] = d->xmat[9 * pole_ + 2];  // xmat['pole_1', 'xz']
    out[3] = d->qvel[0];
    out[4] = d->qvel[1];
  }

 private:
  double pole_cos(const mjData* d) const { return d->xmat[9 * pole_ + 8]; }  // xmat['pole_1', 'zz']
  TaskInfo info_;
  int pole_ = -1, slider_qpos_ = -1, hinge_qpos_ = -1, hinge_dof_ = -1;
};

}  // namespace

std::unique_ptr<Task> make_cartpole_swingup() { return std::make_unique<CartpoleSwingup>(); }

}  // namespace rcac
