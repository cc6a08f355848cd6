// randomizers.cpp — port of dm_control suite/utils/randomizers.py (hinge and slide joints only; the models
// here have no ball or free joints, and a model that had one is rejected rather than silently skipped).
#include <cmath>

#include "actor/mujoco_runtime.h"
#include "actor/tasks/task.h"

namespace rcac {

void randomize_limited_and_rotational_joints(const mjModel* m, mjData* d, NumpyRandomState& random) {
  constexpr double kPi = 3.141592653589793;  // np.pi
  for (int j = 0; j < m->njnt; ++j) {
    const int type = m->jnt_type[j];
    if (type == mjJNT_BALL || type == mjJNT_FREE)
      throw MujocoError("randomize_limited_and_rotational_joints: ball/free joints are not supported");
    mjtNum& q = d->qpos[m->jnt_qposadr[j]];
    if (m->jnt_limited[j]) {
      q = random.uniform(m->jnt_range[2 * j], m->jnt_range[2 * j + 1]);  // uniform(range_min, range_max)
    } else if (type == mjJNT_HINGE) {
      q = random.uniform(-kPi, kPi);  // unlimited hinge: uniform(-pi, pi); unlimited slide untouched
    }
  }
}

}  // namespace rcac
