// train_main.cpp — rcac-train: the synchronous single-process training loop (tools/train/train_loop.h).
//   rcac-train --task T --mode rcac|sac_ae|state --seed S --run-dir D [--config F] [--set k=v ...]
//   rcac-train --resume D [--set k=v ...]
// Exit status: 0 done or stopped cleanly, 2 bad command line or config, 3 non-finite loss, 1 other failure.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "common/config.h"
#include "common/run_folder_lock.h"
#include "learner/learner_loop.h"
#include "learner/mpi_rank_group.h"
#include "learner/mpi_reducer.h"
#include "tools/cli/cli_parse.h"
#include "tools/cli/run_args.h"
#include "tools/launch/rank_env.h"
#include "tools/train/train_loop.h"

int main(int argc, char** argv) {
  // First of all: a SIGINT/SIGTERM/SIGUSR1 forwarded by mpirun or Slurm while MPI starts or the config is read asks
  // for a stop (the loop then ends at once, with exit 0) instead of killing the process by the default action.
  rcac::train::install_stop_handlers();
  if (const std::string why = rcac::tools::srun_without_mpi_rank(); !why.empty()) {
    std::fprintf(stderr, "rcac-train: %s\n", why.c_str());
    return 2;
  }
  // Under mpirun/srun with several ranks: one data-parallel run (tools/train/train_loop.h); a plain start never uses MPI.
  rcac::learner::MpiSession mpi(&argc, &argv);
  CLI::App app{"rcac-train: one environment, one learner, one process (SAC-AE's loop) for RCAC, SAC-AE or state SAC"};
  rcac::tools::RunArgs args;
  bool print_config = false, quiet = false;
  args.add_to(app);
  app.add_flag("--print-config", print_config, "print the resolved configuration and exit");
  app.add_flag("--quiet", quiet, "no console output (the log file is still written)");
  RCAC_PARSE(app, argc, argv);

  rcac::train::TrainOptions o;
  try {
    o.config = args.resolve();
    o.run_dir = args.directory();
    o.resume = args.resuming();
  } catch (const rcac::ConfigError& e) {
    std::fprintf(stderr, "rcac-train: %s\n", e.what());
    return mpi.finish(2, false, "rcac-train");
  }
  if (print_config) {
    std::cout << rcac::to_yaml(o.config);
    return 0;
  }
  if (o.run_dir.empty()) {
    std::fprintf(stderr, "rcac-train: --run-dir is required\n");
    return 2;
  }
  std::unique_ptr<rcac::learner::MpiRankGroup> group;
  if (mpi.active() && mpi.ranks() > 1) {
    group = std::make_unique<rcac::learner::MpiRankGroup>(mpi.comm());
    o.rank = mpi.rank(), o.ranks = mpi.ranks(), o.reducer = &group->reducer(), o.group = group.get();
    // Every rank runs one configuration with one build: rank 0's, key by key (a node with another build, another
    // default config or another command line would hang in a collective or drift apart without a word).
    if (const std::string why = group->compare_lines(rcac::learner::start_up_lines(o.config), "the configuration");
        !why.empty()) {
      if (o.rank == 0)
        std::fprintf(stderr, "rcac-train: refused: %s (every rank must run the same build with the same "
                             "configuration)\n", why.c_str());
      return mpi.finish(2, true, "rcac-train");
    }
    const MPI_Comm comm = mpi.comm();
    o.any_rank = [comm](bool mine) {
      int v = mine ? 1 : 0;
      rcac::learner::check_mpi(MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_INT, MPI_MAX, comm), "MPI_Allreduce");
      return v != 0;
    };
    o.max_rank = [comm](int64_t mine) {
      rcac::learner::check_mpi(MPI_Allreduce(MPI_IN_PLACE, &mine, 1, MPI_INT64_T, MPI_MAX, comm), "MPI_Allreduce");
      return mine;
    };
  }
  // One process per run folder, for the whole run (each rank its own folder: rank k > 0 works in rank-k), taken
  // before anything of the folder is read: a second rcac-train on it (a sweep and a Slurm task on one cell, say) is
  // refused, naming the holder. Every rank agrees, so none is left alone in a collective.
  std::unique_ptr<rcac::RunFolderLock> folder_lock;
  std::string lock_refusal;
  const std::string my_dir = o.rank > 0 ? o.run_dir + "/rank-" + std::to_string(o.rank) : o.run_dir;
  try {
    std::filesystem::create_directories(my_dir);
    folder_lock = std::make_unique<rcac::RunFolderLock>(my_dir, "rcac-train");
  } catch (const rcac::RunFolderBusy& e) {
    lock_refusal = my_dir + " is in use by " + e.what() + ": one process trains a run folder at a time; stop that "
                   "one first (SIGINT), or wait for it";
  } catch (const std::exception& e) {
    lock_refusal = e.what();
  }
  if (o.any_rank ? o.any_rank(!lock_refusal.empty()) : !lock_refusal.empty()) {
    if (!lock_refusal.empty()) std::fprintf(stderr, "rcac-train: %s\n", lock_refusal.c_str());
    return mpi.finish(2, true, "rcac-train");
  }
  if (!folder_lock->node_local_warning().empty() && o.rank == 0)
    std::fprintf(stderr, "rcac-train: warning: %s\n", folder_lock->node_local_warning().c_str());
  // Every rank looks before any writes (rank 0 writes the directory's config.yaml).
  bool taken = !o.resume && std::filesystem::exists(o.run_dir + "/config.yaml");
  if (o.any_rank) taken = o.any_rank(taken);
  if (taken) {
    if (o.rank == 0)
      std::fprintf(stderr, "rcac-train: %s already holds a run; use --resume %s or another --run-dir\n",
                   o.run_dir.c_str(), o.run_dir.c_str());
    return 2;
  }
  o.quiet = quiet;
  bool agreed = false;
  o.exit_agreed = &agreed;
  const int rc = rcac::train::run_training(o);  // before `agreed` is read
  return mpi.finish(rc, agreed, "rcac-train");
}
