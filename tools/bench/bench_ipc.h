// bench_ipc.h — `rcac-bench ipc`: lane insert rate, batch-128 sampling time, weight publish and read times.
#pragma once

#include <CLI/CLI.hpp>

namespace rcac::bench {
void add_ipc_command(CLI::App& app);
}
