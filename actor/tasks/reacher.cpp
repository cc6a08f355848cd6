// reacher.cpp — follows dm_control suite/reacher.py: reacher_easy (target 0.05) and reacher_hard (0.015).
// Sparse reward, 6-dim observation [position(2), to_target(2), velocity(2)]. Never touches stepping.
#include <cmath>
#include <memory>

#include "actor/mujoco_runtime.h"
#include "actor/tasks/domains.h"
#include "actor/tasks/tolerance.h"

namespace rcac {
namespace {

class Reacher final : public Task {
 public:
  Reacher(std::string name, double target_size) : target_size_(target_size) {
    info_ = {std::move(name), "reacher", 0.0, 20.0,
             {"shoulder_angle", "wrist_angle", "to_target_x", "to_target_y", "shoulder_velocity", "wrist_velocity"}};
  }
  const TaskInfo& info() const override { return info_; }
  void bind(const mjModel* m) override {
    target_ = object_id(m, mjOBJ_GEOM, "target");
    finger_ = object_id(m, mjOBJ_GEOM, "finger");
  }
  void initialize_episode(mjModel* m, mjData* d, NumpyRandomState& random) override {
    constexpr double kPi = 3.141592653589793;
    m->geom_size[3 * target_] = target_size_;  // geom_size['target', 0] = self._target_size
    randomize_limited_and_rotational_joints(m, d, random);
    const double angle = random.uniform(0.0, 2.0 * kPi);
    const double radius = random.uniform(0.05, 0.20);
    m->geom_pos[3 * target_ + 0] = radius * std::sin(angle);  // geom_pos['target', 'x'] = radius * sin(angle)
    m->geom_pos[3 * target_ + 1] = radius * std::cos(angle);  // geom_pos['target', 'y'] = radius * cos(angle)
  }
  double reward(const mjModel* m, const mjData* d) const override {
    // tolerance(finger_to_target_dist, (0, radii)), radii = geom_size[['target', 'finger'], 0].sum()
    const double radii = m->geom_size[3 * target_] + m->geom_size[3 * finger_];
    return tolerance(finger_to_target_dist(d), 0.0, radii);
  }
  void observation(const mjModel* m, const mjData* d, double* out) const override {
    out[0] = d->qpos[0];
    out[1] = d->qpos[1];
    out[2] = d->geom_xpos[3 * target_ + 0] - d->geom_xpos[3 * finger_ + 0];  // finger_to_target (target − finger)
    out[3] = d->geom_xpos[3 * target_ + 1] - d->geom_xpos[3 * finger_ + 1];
    out[4] = d->qvel[0];
    out[5] = d->qvel[1];
  }

 private:
  double finger_to_target_dist(const mjData* d) const {
    const double dx = d->geom_xpos[3 * target_ + 0] - d->geom_xpos[3 * finger_ + 0];
    const double dy = d->geom_xpos[3 * target_ + 1] - d->geom_xpos[3 * finger_ + 1];
    return std::sqrt(dx * dx + dy * dy);  // np.linalg.norm of the 2-vector
  }
  TaskInfo info_;
  double target_size_;
  int target_ = -1, finger_ = -1;
};

}  // namespace

std::unique_ptr<Task> make_reacher(const std::string& name, double target_size) {
  return std::make_unique<Reacher>(name, target_size);
}

}  // namespace rcac
