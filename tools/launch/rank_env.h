// rank_env.h — which rank of how many this process is, read from the variables mpirun and srun set (OpenMPI's
// OMPI_COMM_WORLD_RANK/SIZE, PMI_RANK/SIZE of MPICH-style launchers, Slurm's SLURM_PROCID/NTASKS under srun with
// PMIx), without initialising MPI: rcac-launch forks its children and must never be an MPI process itself. Never
// guesses: a plain start is rank 0 of 1.
#pragma once

#include <cstdlib>
#include <string>

namespace rcac::tools {

struct RankEnv {
  int rank = 0, ranks = 1;
  bool launched = false;  // started by mpirun / srun as an MPI task (even one of one: mpirun -np 1 binds it too)
};

inline RankEnv rank_from_environment() {
  auto num = [](const char* v) { return v && *v ? std::atoi(v) : -1; };
  const char* pairs[][2] = {{"OMPI_COMM_WORLD_RANK", "OMPI_COMM_WORLD_SIZE"},
                            {"PMI_RANK", "PMI_SIZE"},
                            {"SLURM_PROCID", "SLURM_NTASKS"}};
  for (const auto& p : pairs) {
    const int r = num(std::getenv(p[0])), n = num(std::getenv(p[1]));
    // Slurm's variables also exist in a batch script outside srun: they count only where srun started this
    // process as an MPI task (its PMIx server set PMIX_RANK), as the learner's MpiSession requires too.
    if (std::string(p[0]) == "SLURM_PROCID" && !std::getenv("PMIX_RANK")) continue;
    if (r >= 0 && n >= 1 && r < n) return {r, n, true};
  }
  return {};
}

// Why this process must not start: srun started it as one of several tasks of a step (SLURM_STEP_NUM_TASKS > 1)
// without an MPI rank to read (no PMIX_RANK, no PMI_RANK: Slurm's MpiDefault=none, srun without --mpi=pmix). Every
// task would then be rank 0 of 1 and train a run of its own into one folder. "" when it may start. A batch script's
// shell has no SLURM_STEP_NUM_TASKS (only srun's tasks do), so it is never refused; RCAC_SRUN_INDEPENDENT_RUNS=1
// says that the tasks are meant as runs of their own (each its own --run-dir and seed) and lets them start.
inline std::string srun_without_mpi_rank() {
  const char* n = std::getenv("SLURM_STEP_NUM_TASKS");
  if (!n || std::atoi(n) <= 1 || std::getenv("PMIX_RANK") || std::getenv("PMI_RANK")) return "";
  if (const char* ok = std::getenv("RCAC_SRUN_INDEPENDENT_RUNS"); ok && std::string(ok) == "1") return "";
  return "started by srun as one of " + std::string(n) + " tasks, but srun gave them no MPI rank (no PMIX_RANK: "
         "the cluster's MpiDefault is not pmix): every task would train a run of its own. For one run over the "
         "tasks start it with srun --mpi=pmix (or mpirun); for independent runs, one per task (each its own "
         "--run-dir), set RCAC_SRUN_INDEPENDENT_RUNS=1";
}

}  // namespace rcac::tools
