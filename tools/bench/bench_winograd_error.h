// bench_winograd_error.h — `rcac-bench winograd-error`: the forward error of the stride-1 3×3 correlation through
// Winograd F(m×m, 3×3) for every tile m, its transformed operands rounded to bf16 (and, for scale, not), beside
// the direct bf16 kernel's, measured on scalar models (winograd_tiles.h) against a double reference: which tile
// sizes could keep the bf16 accuracy bound. An accuracy table, not a timing; it never passes or fails.
#pragma once

#include <CLI/CLI.hpp>

namespace rcac::bench {

void add_winograd_error_command(CLI::App& app);

}  // namespace rcac::bench
