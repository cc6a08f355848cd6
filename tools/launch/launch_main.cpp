// launch_main.cpp — rcac-launch: a multi-process run (tools/launch/launcher.h).
//   rcac-launch [--task T] [--actors N] [--mode M] [--seed S] [--config F] [--set k=v ...] [--run-dir D] [--seconds S]
//   rcac-launch --resume D [--set k=v ...] [--seconds S]
//   mpirun -np N rcac-launch --run-dir D ...   one run over N ranks (docs/cluster.md)
// Exit status: 0 finished or stopped cleanly, 1 the learner died or an actor kept dying, 2 refused, 3 non-finite loss.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>

#include "common/config.h"
#include "tools/cli/cli_parse.h"
#include "tools/launch/launcher.h"
#include "tools/launch/rank_env.h"
#include "tools/cli/run_args.h"

int main(int argc, char** argv) {
  CLI::App app{"rcac-launch: the learner, N actors and the evaluator of one run over shared memory"};
  rcac::tools::RunArgs args;
  int64_t actors = 0;
  bool print_config = false, no_eval = false;
  rcac::tools::LaunchOptions o;
  args.add_to(app);
  app.add_option("--actors", actors, "actor processes, 1..60 (the config's `actors`, 2 by default)")
      ->check(CLI::Range(int64_t{1}, int64_t{60}));
  app.add_option("--seconds", o.seconds, "stop cleanly after this many seconds (0: run to num_env_steps)");
  app.add_flag("--quiet", o.quiet, "no console output (the log files are still written)");
  app.add_flag("--no-eval", no_eval, "start no evaluator (benchmarks)");
  app.add_flag("--print-config", print_config, "print the resolved configuration and exit");
  RCAC_PARSE(app, argc, argv);
  o.eval = !no_eval;
  // Under mpirun/srun this process is one node of a run over several ranks (tools/launch/launcher.h).
  if (const std::string why = rcac::tools::srun_without_mpi_rank(); !why.empty()) {
    std::fprintf(stderr, "rcac-launch: %s\n", why.c_str());
    return 2;
  }
  const rcac::tools::RankEnv re = rcac::tools::rank_from_environment();
  o.rank = re.rank, o.ranks = re.ranks, o.mpi_task = re.launched;
  try {
    std::vector<std::string> extra;
    if (actors > 0) extra.push_back("actors=" + std::to_string(actors));
    if (o.ranks > 1 && o.rank > 0 && args.resuming()) args.rank_folder = args.resume + "/rank-" + std::to_string(o.rank);
    o.config = args.resolve(extra);
    o.run_dir = args.directory();
    o.resume = args.resuming();
    if (o.run_dir.empty() && o.ranks > 1)  // a time stamp could differ between the ranks
      throw rcac::ConfigError("a run over " + std::to_string(o.ranks) + " ranks needs --run-dir (the same on every rank)");
    if (o.run_dir.empty()) {
      char stamp[32];
      const std::time_t t = std::time(nullptr);
      std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::localtime(&t));
      o.run_dir = "runs/" + o.config.task + "-" + o.config.mode + "-s" + std::to_string(o.config.seed) + "-" + stamp;
    }
  } catch (const rcac::ConfigError& e) {
    if (o.ranks > 1)
      std::fprintf(stderr, "rcac-launch (rank %d): %s\n", o.rank, e.what());
    else
      std::fprintf(stderr, "rcac-launch: %s\n", e.what());
    return 2;
  }
  if (print_config) {
    std::cout << rcac::to_yaml(o.config);
    return 0;
  }
  rcac::tools::install_launch_signal_handlers();
  try {
    return rcac::tools::run_launch(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rcac-launch: %s\n", e.what());
    return 1;
  }
}
