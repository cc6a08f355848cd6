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

}  // namespace rcac::tools
