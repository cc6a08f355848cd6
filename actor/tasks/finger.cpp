// finger.cpp — follows dm_control suite/finger.py: finger_spin and finger_turn_easy/hard. Observations come
// from the sensors (sensordata), as upstream. Never touches stepping.
#include <cmath>
#include <memory>
#include <stdexcept>

#include "actor/mujoco_runtime.h"
#include "actor/tasks/domains.h"

namespace rcac {
namespace {

constexpr double kSpinVelocity = 15.0;  // _SPIN_VELOCITY
constexpr int kMaxAttempts = 1000;      // _set_random_joint_angles(max_attempts=1000)

class Finger : public Task {
 public:
  const TaskInfo& info() const override { return info_; }
  void bind(const mjModel* m) override {
    auto sensor = [&](const char* name) { return m->sensor_adr[object_id(m, mjOBJ_SENSOR, name)]; };
    s_proximal_ = sensor("proximal");
    s_distal_ = sensor("distal");
    s_proximal_vel_ = sensor("proximal_velocity");
    s_distal_vel_ = sensor("distal_velocity");
    s_hinge_vel_ = sensor("hinge_velocity");
    s_tip_ = sensor("tip");
    s_target_ = sensor("target");
    s_spinner_ = sensor("spinner");
    s_touchtop_ = sensor("touchtop");
    s_touchbottom_ = sensor("touchbottom");
    target_site_ = object_id(m, mjOBJ_SITE, "target");
    tip_site_ = object_id(m, mjOBJ_SITE, "tip");
    hinge_joint_ = object_id(m, mjOBJ_JOINT, "hinge");
    cap1_ = object_id(m, mjOBJ_GEOM, "cap1");
  }

 protected:
  // _set_random_joint_angles: sample joints until the finger and spinner do not touch.
  void set_random_joint_angles(mjModel* m, mjData* d, NumpyRandomState& random) const {
    for (int attempt = 0; attempt < kMaxAttempts; ++attempt) {
      randomize_limited_and_rotational_joints(m, d, random);
      forward_without_actuation(m, d);  // physics.after_reset()
      if (d->ncon == 0) return;
    }
    throw std::runtime_error("finger: could not find a collision-free state after 1000 attempts");
  }
  // position = [joint_angles(2), tip_position(2)]; velocity(3); touch(2). Returns elements written (9).
  int common_observation(const mjData* d, double* out) const {
    const double* s = d->sensordata;
    out[0] = s[s_proximal_];
    out[1] = s[s_distal_];
    out[2] = s[s_tip_ + 0] - s[s_spinner_ + 0];  // tip_position: (tip − spinner)[x, z]
    out[3] = s[s_tip_ + 2] - s[s_spinner_ + 2];
    out[4] = s[s_proximal_vel_];
    out[5] = s[s_distal_vel_];
    out[6] = s[s_hinge_vel_];
    out[7] = std::log1p(s[s_touchtop_]);  // touch = log1p(sensordata[['touchtop', 'touchbottom']])
    out[8] = std::log1p(s[s_touchbottom_]);
    return 9;
  }
  TaskInfo info_;
  int s_proximal_ = -1, s_distal_ = -1, s_proximal_vel_ = -1, s_distal_vel_ = -1, s_hinge_vel_ = -1;
  int s_tip_ = -1, s_target_ = -1, s_spinner_ = -1, s_touchtop_ = -1, s_touchbottom_ = -1;
  int target_site_ = -1, tip_site_ = -1, hinge_joint_ = -1, cap1_ = -1;

  static std::vector<std::string> common_names() {
    return {"proximal_angle", "distal_angle", "tip_x", "tip_z", "proximal_velocity", "distal_velocity",
            "hinge_velocity", "touch_top", "touch_bottom"};
  }
};

class FingerSpin final : public Finger {
 public:
  FingerSpin() { info_ = {"finger_spin", "finger", 0.02, 20.0, common_names()}; }
  void initialize_episode(mjModel* m, mjData* d, NumpyRandomState& random) override {
    m->site_rgba[4 * target_site_ + 3] = 0;  // site_rgba['target', 3] = 0
    m->site_rgba[4 * tip_site_ + 3] = 0;     // site_rgba['tip', 3] = 0
    m->dof_damping[m->jnt_dofadr[hinge_joint_]] = 0.03;  // dof_damping['hinge'] = .03
    set_random_joint_angles(m, d, random);
  }
  double reward(const mjModel*, const mjData* d) const override {
    return d->sensordata[s_hinge_vel_] <= -kSpinVelocity ? 1.0 : 0.0;  // float(hinge_velocity <= -15)
  }
  void observation(const mjModel*, const mjData* d, double* out) const override { common_observation(d, out); }
};

class FingerTurn final : public Finger {
 public:
  FingerTurn(std::string name, double target_radius) : target_radius_(target_radius) {
    auto names = common_names();
    names.insert(names.end(), {"target_x", "target_z", "dist_to_target"});
    info_ = {std::move(name), "finger", 0.02, 20.0, std::move(names)};
  }
  void initialize_episode(mjModel* m, mjData* d, NumpyRandomState& random) override {
    constexpr double kPi = 3.141592653589793;
    const double target_angle = random.uniform(-kPi, kPi);
    const double hinge_x = d->xanchor[3 * hinge_joint_ + 0];  // xanchor['hinge', ['x', 'z']]
    const double hinge_z = d->xanchor[3 * hinge_joint_ + 2];
    const double* cap = m->geom_size + 3 * cap1_;
    const double radius = cap[0] + cap[1] + cap[2];  // geom_size['cap1'].sum()
    m->site_pos[3 * target_site_ + 0] = hinge_x + radius * std::sin(target_angle);
    m->site_pos[3 * target_site_ + 2] = hinge_z + radius * std::cos(target_angle);
    m->site_size[3 * target_site_ + 0] = target_radius_;
    set_random_joint_angles(m, d, random);
  }
  double reward(const mjModel* m, const mjData* d) const override {
    return dist_to_target(m, d) <= 0.0 ? 1.0 : 0.0;
  }
  void observation(const mjModel* m, const mjData* d, double* out) const override {
    const int n = common_observation(d, out);
    out[n + 0] = target_x(d);
    out[n + 1] = target_z(d);
    out[n + 2] = dist_to_target(m, d);
  }

 private:
  double target_x(const mjData* d) const { return d->sensordata[s_target_ + 0] - d->sensordata[s_spinner_ + 0]; }
  double target_z(const mjData* d) const { return d->sensordata[s_target_ + 2] - d->sensordata[s_spinner_ + 2]; }
  // norm(target_position − tip_position) − site_size['target', 0]
  double dist_to_target(const mjModel* m, const mjData* d) const {
    const double* s = d->sensordata;
    const double dx = target_x(d) - (s[s_tip_ + 0] - s[s_spinner_ + 0]);
    const double dz = target_z(d) - (s[s_tip_ + 2] - s[s_spinner_ + 2]);
    return std::sqrt(dx * dx + dz * dz) - m->site_size[3 * target_site_];
  }
  double target_radius_;
};

}  // namespace

std::unique_ptr<Task> make_finger_spin() { return std::make_unique<FingerSpin>(); }
std::unique_ptr<Task> make_finger_turn(const std::string& name, double target_radius) {
  return std::make_unique<FingerTurn>(name, target_radius);
}

}  // namespace rcac
