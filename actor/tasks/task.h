// task.h — one DMC task: what its episode start, reward and observation are (dm_control's Task interface).
// A task owns no physics; it reads and (at episode start) writes the mjModel/mjData the environment owns.
// Must never step the physics itself: stepping semantics live in environment.cpp only.
#pragma once

#include <mujoco/mujoco.h>

#include <string>
#include <vector>

#include "common/numpy_random.h"

namespace rcac {

struct TaskInfo {
  std::string name;                          // e.g. "cartpole_swingup"
  std::string domain;                        // model file stem: "cartpole"
  double control_timestep = 0.0;             // seconds; 0 = one physics step per control step
  double time_limit = 0.0;                   // seconds
  std::vector<std::string> observation_names;  // one per element of the flat state observation, spec order
};

class Task {
 public:
  virtual ~Task() = default;
  virtual const TaskInfo& info() const = 0;
  // Looks up the ids the task needs; called once after the model is loaded. Throws if any is missing.
  virtual void bind(const mjModel* m) = 0;
  // dm_control's initialize_episode: may change model fields (target sizes, damping) and data.qpos/qvel.
  virtual void initialize_episode(mjModel* m, mjData* d, NumpyRandomState& random) = 0;
  virtual double reward(const mjModel* m, const mjData* d) const = 0;
  // Writes info().observation_names.size() doubles.
  virtual void observation(const mjModel* m, const mjData* d, double* out) const = 0;
};

// randomizers.randomize_limited_and_rotational_joints: one draw per limited hinge/slide or unlimited hinge.
void randomize_limited_and_rotational_joints(const mjModel* m, mjData* d, NumpyRandomState& random);

}  // namespace rcac
