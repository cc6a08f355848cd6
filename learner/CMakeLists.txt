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
  rcure_window.cpp
  learner_loop.cpp
)
target_include_directories(rcac_learner PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rcac_learner PUBLIC rcac_common rcac_ipc)

# The data-parallel learner's collectives (OpenMPI), kept out of rcac_learner so that only the processes that can
# be MPI ranks link MPI.
add_library(rcac_mpi mpi_reducer.cpp mpi_rank_group.cpp)
target_link_libraries(rcac_mpi PUBLIC rcac_learner MPI::MPI_C)
# The C API only: OpenMPI's deprecated C++ bindings would otherwise come with <mpi.h>.
target_compile_definitions(rcac_mpi PUBLIC OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
