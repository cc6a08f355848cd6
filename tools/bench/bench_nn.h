// bench_nn.h — `rcac-bench nn`: per-layer forward/backward times and GFLOP/s, the network work of one full
// RCAC update (mean over a 2-update cycle), and batch-1 actor inference.
#pragma once

#include <CLI/CLI.hpp>

namespace rcac::bench {
void add_nn_command(CLI::App& app);
}
