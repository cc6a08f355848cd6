# rcac_actor: tasks, physics environment, OSMesa renderer and the pixel wrapper (later: the actor loop).
add_library(rcac_actor
  mujoco_runtime.cpp
  environment.cpp
  osmesa_context.cpp
  renderer.cpp
  pixel_env.cpp
  task_defaults.cpp
  evaluate.cpp
  probe_set.cpp
  actor_loop.cpp
  tasks/tolerance.cpp
  tasks/randomizers.cpp
  tasks/registry.cpp
  tasks/reacher.cpp
  tasks/cartpole.cpp
  tasks/ball_in_cup.cpp
  tasks/finger.cpp
)
target_include_directories(rcac_actor PUBLIC ${PROJECT_SOURCE_DIR})
# OSMesa only: it exports the GL entry points MuJoCo's loader resolves; libGL is never linked.
target_link_libraries(rcac_actor PUBLIC rcac_common rcac_ipc mujoco::mujoco PkgConfig::OSMESA yaml-cpp)
