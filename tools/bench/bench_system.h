// bench_system.h — `rcac-bench system`: the whole pipeline (rcac-launch with real learner and actor processes, the
// replay limiter off) for each actor count, next to each stage measured alone, so the bottleneck is visible.
#pragma once

#include <CLI/CLI.hpp>

namespace rcac::bench {
void add_system_command(CLI::App& app);
}
