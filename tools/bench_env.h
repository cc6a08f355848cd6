// bench_env.h — `rcac-bench env`: physics, render and agent-step throughput per task.
#pragma once

#include <CLI/CLI.hpp>

namespace rcac::bench {
void add_env_command(CLI::App& app);
}
