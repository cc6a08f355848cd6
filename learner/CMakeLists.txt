# rcac_learner: the RAE, SAC and RCAC updates, checkpoints and metrics. Uses ipc and common, never actor.
add_library(rcac_learner
  sac_losses.cpp
  rae_loss.cpp
  finite_guard.cpp
  sac_agent.cpp
  rcac_update.cpp
  checkpoint.cpp
  metrics.cpp
  diagnostics.cpp
  learner_loop.cpp
)
target_include_directories(rcac_learner PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rcac_learner PUBLIC rcac_common rcac_ipc)
