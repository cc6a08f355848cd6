// winograd_error_test.cpp — `rcac-bench winograd-error --json` as a user runs it: every tile and scheme the table
// promises with its products per output, and the rows whose errors the docs' conclusions rest on (docs/benchmarks.md,
// 2026-12-24) on the right side of the bounds; a bad seed count refused. Runs the real binary; never reads the docs.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <map>
#include <string>

#include "common/nn/accuracy.h"
#include "tests/tools/run_command.h"

namespace {

TEST(WinogradError, TheTablePrintsEveryTileAndSchemeWithItsProducts) {
  const auto r = rcac::testing::run_command(std::string(RCAC_BENCH_BIN) + " winograd-error --seeds 1 --json");
  ASSERT_EQ(r.status, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  using rcac::nn::accuracy::kBf16ForwardBound;
  using rcac::nn::accuracy::kBf16WinogradForwardBound;
  EXPECT_DOUBLE_EQ(j["direct_bound"].get<double>(), kBf16ForwardBound);
  std::map<std::string, nlohmann::json> rows;
  for (const auto& row : j["rows"]) rows[row["kernel"].get<std::string>()] = row;
  ASSERT_EQ(rows.size(), 1u + 5u * 5u);  // direct, and 5 tiles × {fp32, once, U split, V split, both split}
  // Every row's products: 9 for the direct kernel; (m + 2)²/m² per product for tile m, times 1, 2 or 3 products.
  const std::map<std::string, int> per_scheme{{"fp32", 1}, {"U, V in bf16", 1}, {"U split, V in bf16", 2},
                                              {"U in bf16, V split", 2}, {"U, V split", 3}};
  for (const auto& [name, row] : rows) {
    const int m = row["tile"].get<int>();
    const double want = m == 0 ? 9.0 : (m + 2.0) * (m + 2.0) / (m * m) * per_scheme.at(row["rounding"].get<std::string>());
    EXPECT_DOUBLE_EQ(row["products_per_output"].get<double>(), want) << name;
  }
  const auto worst = [&](int m, const std::string& scheme) {
    const auto& row = m == 0 ? rows.at("direct, x and w in bf16")
                             : rows.at("F(" + std::to_string(m) + "x" + std::to_string(m) + ",3x3), " + scheme);
    return std::max(row["conv_err_over_rms"].get<double>(), row["deconv_err_over_rms"].get<double>());
  };
  // The rows the docs' conclusions rest on (values with --seeds 1 in the comments). The direct kernel meets its
  // bound (0.0063); F(2×2) rounded once errs more (0.0099), with V split it meets (0.0062).
  EXPECT_LE(worst(0, ""), kBf16ForwardBound);
  EXPECT_GT(worst(2, "U, V in bf16"), worst(0, ""));
  EXPECT_LE(worst(2, "U in bf16, V split"), kBf16ForwardBound);
  // F(3×3)–F(6×6) rounded once or with one operand split fail both bounds (≥ 0.036); both split, they meet the
  // direct bound ten times over (≤ 4.9e-4); F(8×8) fails even both split (0.074).
  for (const int m : {3, 4, 6}) {
    for (const char* scheme : {"U, V in bf16", "U split, V in bf16", "U in bf16, V split"})
      EXPECT_GT(worst(m, scheme), 2 * kBf16WinogradForwardBound) << m << " " << scheme;
    EXPECT_LT(worst(m, "U, V split"), 0.1 * kBf16ForwardBound) << m;
  }
  EXPECT_GT(worst(8, "U, V split"), kBf16WinogradForwardBound);
}

TEST(WinogradError, RefusesABadSeedCount) {
  const auto r = rcac::testing::run_command(std::string(RCAC_BENCH_BIN) + " winograd-error --seeds 0 2>&1");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.out.find("--seeds"), std::string::npos) << r.out;
}

}  // namespace
