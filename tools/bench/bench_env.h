// bench_env.h — `rcac-bench env`: physics, render and agent-step throughput per task.
#pragma once

#include <CLI/CLI.hpp>

#include <string>

#include "actor/renderer.h"

namespace rcac::bench {
void add_env_command(CLI::App& app);
// mj_step calls per second with random controls; frames per second of one renderer (both also used by
// `rcac-bench system` for its stages-alone table).
double physics_rate(const std::string& task, double seconds);
double render_rate(const std::string& task, int size, RenderQuality q, double seconds);
}
