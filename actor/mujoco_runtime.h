// mujoco_runtime.h — process-wide MuJoCo set-up: error/warning hooks that throw or count instead of MuJoCo's
// default (which waits on stdin forever), model loading with readable errors, and name→id lookups.
// Never call MuJoCo before install_mujoco_handlers() has run (every function here runs it first).
#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <stdexcept>
#include <string>

namespace rcac {

struct MujocoError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

void install_mujoco_handlers();      // idempotent; thread-safe
long mujoco_warning_count();         // warnings MuJoCo printed since start (tests require 0)

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
using DataPtr = std::unique_ptr<mjData, DataDeleter>;

ModelPtr load_model_xml(const std::string& path);     // throws MujocoError naming the file and the parser's message
int object_id(const mjModel* m, mjtObj type, const char* name);  // throws if the model lacks it

// dm_control's physics.after_reset(): mj_forward with actuation disabled.
void forward_without_actuation(const mjModel* m, mjData* d);

}  // namespace rcac
