// bench_winograd_error.h — `rcac-bench winograd-error`: the forward error of the stride-1 3×3 correlation through
// Winograd F(m×m, 3×3) for m = 2, 3, 4, 6, 8, its transformed operands in fp32, rounded to bf16 once, or with U, V
// or both split into two bf16 parts, beside the direct bf16 kernel's, measured on scalar models (winograd_tiles.h)
// against a double reference: which tiles and roundings could keep the bf16 accuracy bound, at how many products.
// An accuracy table, not a timing; it never passes or fails.
#pragma once

#include <CLI/CLI.hpp>

namespace rcac::bench {

void add_winograd_error_command(CLI::App& app);

}  // namespace rcac::bench
