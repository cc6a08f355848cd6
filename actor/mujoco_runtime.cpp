// mujoco_runtime.cpp — the hooks behind mujoco_runtime.h. The error hook throws (MuJoCo's C code is built with
// unwind tables on Debian amd64); it must never block or read stdin.
#include "actor/mujoco_runtime.h"

#include <atomic>
#include <cstdio>
#include <mutex>

namespace rcac {

namespace {
std::atomic<long> g_warnings{0};

void on_error(const char* msg) { throw MujocoError(std::string("MuJoCo error: ") + msg); }
void on_warning(const char* msg) {
  g_warnings.fetch_add(1, std::memory_order_relaxed);
  std::fprintf(stderr, "MuJoCo warning: %s\n", msg);
}
}  // namespace

void install_mujoco_handlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = on_error;
    mju_user_warning = on_warning;
  });
}

long mujoco_warning_count() { return g_warnings.load(std::memory_order_relaxed); }

ModelPtr load_model_xml(const std::string& path) {
  install_mujoco_handlers();
  char error[1024] = {0};
  mjModel* m = mj_loadXML(path.c_str(), nullptr, error, sizeof(error));
  if (!m) throw MujocoError("cannot load model " + path + ": " + error);
  return ModelPtr(m);
}

int object_id(const mjModel* m, mjtObj type, const char* name) {
  const int id = mj_name2id(m, type, name);
  if (id < 0) throw MujocoError(std::string("model has no ") + mju_type2Str(type) + " named '" + name + "'");
  return id;
}

void forward_without_actuation(const mjModel* m, mjData* d) {
  // mj_forward reads the flag from the model; restore it even if MuJoCo throws.
  auto* mm = const_cast<mjModel*>(m);
  const int saved = mm->opt.disableflags;
  mm->opt.disableflags |= mjDSBL_ACTUATION;
  try {
    mj_forward(mm, d);
  } catch (...) {
    mm->opt.disableflags = saved;
    throw;
  }
  mm->opt.disableflags = saved;
}

}  // namespace rcac
