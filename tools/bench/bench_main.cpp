// rcac-bench — throughput benchmarks, one subcommand per stage (env, nn, ipc), the whole pipeline (system) and the CPU's
// own multiply-add rates (peak), and the accuracy of bf16 Winograd tiles (winograd-error).
// Benchmarks print tables and JSON; they never pass or fail on a timing.
#include <CLI/CLI.hpp>

#include <cstdio>

#include "learner/mpi_reducer.h"
#include "tools/cli/cli_parse.h"

#include "tools/bench/bench_env.h"
#include "tools/bench/bench_ipc.h"
#include "tools/bench/bench_nn.h"
#include "tools/bench/bench_peak.h"
#include "tools/bench/bench_system.h"
#include "tools/bench/bench_winograd_error.h"

int main(int argc, char** argv) {
  // Under mpirun/srun `rcac-bench nn` times the data-parallel update; a plain start never touches MPI.
  rcac::learner::MpiSession mpi(&argc, &argv);
  CLI::App app{"rcac-bench: measure rcac's stages on this machine"};
  app.require_subcommand(1);
  app.option_defaults()->always_capture_default();  // every subcommand's --help shows each option's default
  rcac::bench::add_env_command(app);
  rcac::bench::add_nn_command(app);
  rcac::bench::add_ipc_command(app);
  rcac::bench::add_system_command(app);
  rcac::bench::add_peak_command(app);
  rcac::bench::add_winograd_error_command(app);
  try {
    RCAC_PARSE(app, argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rcac-bench: error: %s\n", e.what());
    if (mpi.active() && mpi.ranks() > 1) MPI_Abort(MPI_COMM_WORLD, 1);  // no rank left waiting in a collective
    return 1;
  }
  return 0;
}
