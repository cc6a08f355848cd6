// reference_models_test.cpp — our MJCF models against dm_control's originals, read from the folder that
// RCAC_DMC_REFERENCE_DIR names (a copy of dm_control's suite/ with its .xml files; never part of this project:
// skipped, saying why, when the variable is unset or a file is absent). The compiled models must agree field by field,
// and 1000 steps under the same actions must give the same states. Tolerance: 1e-12 absolute (the compiled
// numbers are equal, so the trajectories are expected to be bit-identical; the slack only guards against
// compiler-level reassociation of equal inputs, which would still show as ~1e-16).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>

#include "actor/mujoco_runtime.h"
#include "common/numpy_random.h"
#include "common/project_paths.h"

namespace rcac {
namespace {

std::string reference_dir() {
  const char* d = std::getenv("RCAC_DMC_REFERENCE_DIR");
  return d ? d : "";
}

class ReferenceModel : public testing::TestWithParam<const char*> {
 protected:
  void SetUp() override {
    if (reference_dir().empty())
      GTEST_SKIP() << "RCAC_DMC_REFERENCE_DIR is unset (set it to a folder of dm_control's suite .xml files)";
    const std::string ref = reference_dir() + "/" + GetParam() + ".xml";
    if (!std::filesystem::exists(ref)) GTEST_SKIP() << "reference model " << ref << " is absent";
    ours_ = load_model_xml(models_dir() + "/" + GetParam() + ".xml");
    theirs_ = load_model_xml(ref);
  }
  ModelPtr ours_, theirs_;
};

template <class T>
void expect_same(const char* field, const T* a, const T* b, int n, double tol = 0.0) {
  double worst = 0;
  int where = -1;
  for (int i = 0; i < n; ++i) {
    const double d = std::abs(static_cast<double>(a[i]) - static_cast<double>(b[i]));
    if (d > worst) worst = d, where = i;
  }
  EXPECT_LE(worst, tol) << field << " differs at element " << where << " by " << worst;
}

TEST_P(ReferenceModel, CompilesToTheSameSizesNamesAndPhysicalFacts) {
  const mjModel* a = ours_.get();
  const mjModel* b = theirs_.get();
#define RCAC_SIZE(f) EXPECT_EQ(a->f, b->f) << #f
  RCAC_SIZE(nq); RCAC_SIZE(nv); RCAC_SIZE(nu); RCAC_SIZE(nbody); RCAC_SIZE(njnt); RCAC_SIZE(ngeom);
  RCAC_SIZE(nsite); RCAC_SIZE(ncam); RCAC_SIZE(nlight); RCAC_SIZE(nmat); RCAC_SIZE(ntex); RCAC_SIZE(nsensor);
  RCAC_SIZE(nsensordata); RCAC_SIZE(ntendon); RCAC_SIZE(nwrap); RCAC_SIZE(ntexdata);
  RCAC_SIZE(opt.integrator); RCAC_SIZE(opt.cone); RCAC_SIZE(opt.iterations); RCAC_SIZE(opt.disableflags);
  RCAC_SIZE(opt.enableflags); RCAC_SIZE(vis.quality.shadowsize); RCAC_SIZE(vis.headlight.active);
#undef RCAC_SIZE
  if (HasFailure()) return;
  EXPECT_EQ(a->opt.timestep, b->opt.timestep);
  expect_same("gravity", a->opt.gravity, b->opt.gravity, 3);
  EXPECT_EQ(a->stat.extent, b->stat.extent);
  expect_same("stat.center", a->stat.center, b->stat.center, 3);
  expect_same("headlight.ambient", a->vis.headlight.ambient, b->vis.headlight.ambient, 3);
  expect_same("headlight.diffuse", a->vis.headlight.diffuse, b->vis.headlight.diffuse, 3);
  expect_same("headlight.specular", a->vis.headlight.specular, b->vis.headlight.specular, 3);
  EXPECT_EQ(a->vis.map.znear, b->vis.map.znear);

  for (mjtObj type : {mjOBJ_BODY, mjOBJ_JOINT, mjOBJ_GEOM, mjOBJ_SITE, mjOBJ_CAMERA, mjOBJ_LIGHT, mjOBJ_MATERIAL,
                      mjOBJ_TEXTURE, mjOBJ_ACTUATOR, mjOBJ_SENSOR, mjOBJ_TENDON}) {
    const int n = type == mjOBJ_BODY ? a->nbody : type == mjOBJ_JOINT ? a->njnt : type == mjOBJ_GEOM ? a->ngeom
                : type == mjOBJ_SITE ? a->nsite : type == mjOBJ_CAMERA ? a->ncam : type == mjOBJ_LIGHT ? a->nlight
                : type == mjOBJ_MATERIAL ? a->nmat : type == mjOBJ_TEXTURE ? a->ntex : type == mjOBJ_ACTUATOR ? a->nu
                : type == mjOBJ_SENSOR ? a->nsensor : a->ntendon;
    for (int i = 0; i < n; ++i) {
      const char* na = mj_id2name(a, type, i);
      const char* nb = mj_id2name(b, type, i);
      EXPECT_STREQ(na ? na : "", nb ? nb : "") << mju_type2Str(type) << " " << i;
    }
  }

  expect_same("body_parentid", a->body_parentid, b->body_parentid, a->nbody);
  expect_same("body_mass", a->body_mass, b->body_mass, a->nbody);
  expect_same("body_inertia", a->body_inertia, b->body_inertia, 3 * a->nbody);
  expect_same("body_pos", a->body_pos, b->body_pos, 3 * a->nbody);
  expect_same("body_quat", a->body_quat, b->body_quat, 4 * a->nbody);
  expect_same("body_ipos", a->body_ipos, b->body_ipos, 3 * a->nbody);
  expect_same("body_iquat", a->body_iquat, b->body_iquat, 4 * a->nbody);
  expect_same("jnt_type", a->jnt_type, b->jnt_type, a->njnt);
  expect_same("jnt_limited", a->jnt_limited, b->jnt_limited, a->njnt);
  expect_same("jnt_range", a->jnt_range, b->jnt_range, 2 * a->njnt);
  expect_same("jnt_axis", a->jnt_axis, b->jnt_axis, 3 * a->njnt);
  expect_same("jnt_pos", a->jnt_pos, b->jnt_pos, 3 * a->njnt);
  expect_same("jnt_stiffness", a->jnt_stiffness, b->jnt_stiffness, a->njnt);
  expect_same("jnt_solref", a->jnt_solref, b->jnt_solref, mjNREF * a->njnt);
  expect_same("jnt_solimp", a->jnt_solimp, b->jnt_solimp, mjNIMP * a->njnt);
  expect_same("qpos0", a->qpos0, b->qpos0, a->nq);
  expect_same("qpos_spring", a->qpos_spring, b->qpos_spring, a->nq);
  expect_same("dof_damping", a->dof_damping, b->dof_damping, a->nv);
  expect_same("dof_frictionloss", a->dof_frictionloss, b->dof_frictionloss, a->nv);
  expect_same("dof_armature", a->dof_armature, b->dof_armature, a->nv);
  expect_same("geom_type", a->geom_type, b->geom_type, a->ngeom);
  expect_same("geom_bodyid", a->geom_bodyid, b->geom_bodyid, a->ngeom);
  expect_same("geom_size", a->geom_size, b->geom_size, 3 * a->ngeom);
  expect_same("geom_pos", a->geom_pos, b->geom_pos, 3 * a->ngeom);
  expect_same("geom_quat", a->geom_quat, b->geom_quat, 4 * a->ngeom);
  expect_same("geom_contype", a->geom_contype, b->geom_contype, a->ngeom);
  expect_same("geom_conaffinity", a->geom_conaffinity, b->geom_conaffinity, a->ngeom);
  expect_same("geom_condim", a->geom_condim, b->geom_condim, a->ngeom);
  expect_same("geom_friction", a->geom_friction, b->geom_friction, 3 * a->ngeom);
  expect_same("geom_solref", a->geom_solref, b->geom_solref, mjNREF * a->ngeom);
  expect_same("geom_solimp", a->geom_solimp, b->geom_solimp, mjNIMP * a->ngeom);
  expect_same("geom_matid", a->geom_matid, b->geom_matid, a->ngeom);
  expect_same("geom_group", a->geom_group, b->geom_group, a->ngeom);
  expect_same("geom_rgba", a->geom_rgba, b->geom_rgba, 4 * a->ngeom);
  expect_same("site_type", a->site_type, b->site_type, a->nsite);
  expect_same("site_bodyid", a->site_bodyid, b->site_bodyid, a->nsite);
  expect_same("site_size", a->site_size, b->site_size, 3 * a->nsite);
  expect_same("site_pos", a->site_pos, b->site_pos, 3 * a->nsite);
  expect_same("site_quat", a->site_quat, b->site_quat, 4 * a->nsite);
  expect_same("site_group", a->site_group, b->site_group, a->nsite);
  expect_same("site_matid", a->site_matid, b->site_matid, a->nsite);
  expect_same("site_rgba", a->site_rgba, b->site_rgba, 4 * a->nsite);
  expect_same("cam_mode", a->cam_mode, b->cam_mode, a->ncam);
  expect_same("cam_bodyid", a->cam_bodyid, b->cam_bodyid, a->ncam);
  expect_same("cam_pos", a->cam_pos, b->cam_pos, 3 * a->ncam);
  expect_same("cam_quat", a->cam_quat, b->cam_quat, 4 * a->ncam);
  expect_same("cam_fovy", a->cam_fovy, b->cam_fovy, a->ncam);
  expect_same("light_directional", a->light_directional, b->light_directional, a->nlight);
  expect_same("light_pos", a->light_pos, b->light_pos, 3 * a->nlight);
  expect_same("light_dir", a->light_dir, b->light_dir, 3 * a->nlight);
  expect_same("light_diffuse", a->light_diffuse, b->light_diffuse, 3 * a->nlight);
  expect_same("light_specular", a->light_specular, b->light_specular, 3 * a->nlight);
  expect_same("mat_rgba", a->mat_rgba, b->mat_rgba, 4 * a->nmat);
  expect_same("mat_reflectance", a->mat_reflectance, b->mat_reflectance, a->nmat);
  expect_same("mat_texid", a->mat_texid, b->mat_texid, a->nmat);
  expect_same("mat_texuniform", a->mat_texuniform, b->mat_texuniform, a->nmat);
  expect_same("mat_texrepeat", a->mat_texrepeat, b->mat_texrepeat, 2 * a->nmat);
  expect_same("tex_width", a->tex_width, b->tex_width, a->ntex);
  expect_same("tex_height", a->tex_height, b->tex_height, a->ntex);
  expect_same("tex_rgb", a->tex_rgb, b->tex_rgb, a->ntexdata);
  expect_same("actuator_gear", a->actuator_gear, b->actuator_gear, 6 * a->nu);
  expect_same("actuator_ctrlrange", a->actuator_ctrlrange, b->actuator_ctrlrange, 2 * a->nu);
  expect_same("actuator_ctrllimited", a->actuator_ctrllimited, b->actuator_ctrllimited, a->nu);
  expect_same("actuator_trnid", a->actuator_trnid, b->actuator_trnid, 2 * a->nu);
  expect_same("sensor_type", a->sensor_type, b->sensor_type, a->nsensor);
  expect_same("sensor_objid", a->sensor_objid, b->sensor_objid, a->nsensor);
  expect_same("sensor_adr", a->sensor_adr, b->sensor_adr, a->nsensor);
  expect_same("tendon_range", a->tendon_range, b->tendon_range, 2 * a->ntendon);
  expect_same("tendon_limited", a->tendon_limited, b->tendon_limited, a->ntendon);
  expect_same("tendon_width", a->tendon_width, b->tendon_width, a->ntendon);
  expect_same("tendon_length0", a->tendon_length0, b->tendon_length0, a->ntendon);
  expect_same("wrap_objid", a->wrap_objid, b->wrap_objid, a->nwrap);
}

TEST_P(ReferenceModel, ThousandStepsUnderTheSameActionsGiveTheSameStates) {
  const mjModel* a = ours_.get();
  const mjModel* b = theirs_.get();
  ASSERT_EQ(a->nq, b->nq);
  ASSERT_EQ(a->nu, b->nu);
  DataPtr da(mj_makeData(a)), db(mj_makeData(b));
  NumpyRandomState rng(2024);
  // A random, collision-prone start: every joint displaced within ±0.5 of its reference.
  for (int i = 0; i < a->nq; ++i) da->qpos[i] = db->qpos[i] = a->qpos0[i] + rng.uniform(-0.5, 0.5);
  mj_forward(a, da.get());
  mj_forward(b, db.get());
  double worst = 0;
  int contacts = 0;
  for (int t = 0; t < 1000; ++t) {
    for (int i = 0; i < a->nu; ++i) da->ctrl[i] = db->ctrl[i] = rng.uniform(-1, 1);
    mj_step(a, da.get());
    mj_step(b, db.get());
    contacts += da->ncon;
    for (int i = 0; i < a->nq; ++i) worst = std::max(worst, std::abs(da->qpos[i] - db->qpos[i]));
    for (int i = 0; i < a->nv; ++i) worst = std::max(worst, std::abs(da->qvel[i] - db->qvel[i]));
    for (int i = 0; i < a->nsensordata; ++i) worst = std::max(worst, std::abs(da->sensordata[i] - db->sensordata[i]));
  }
  RecordProperty("max_state_difference", std::to_string(worst));
  std::printf("[ %s ] max |state difference| over 1000 steps: %.3g (contacts seen: %d)\n", GetParam(), worst, contacts);
  EXPECT_LE(worst, 1e-12);
}

INSTANTIATE_TEST_SUITE_P(Dmc, ReferenceModel, testing::Values("cartpole", "reacher", "ball_in_cup", "finger"));

}  // namespace
}  // namespace rcac
