// winograd_error_test.cpp — `rcac-bench winograd-error --json` as a user runs it: every tile and scheme the table
// promises, each row's products per output, and the rows whose errors the docs' conclusions rest on on the right
// side of the bounds. Runs the real binary; never reads the docs.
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
  EXPECT_DOUBLE_EQ(j["direct_bound"].get<double>(), rcac::nn::accuracy::kBf16ForwardBound);
  std::map<std::string, nlohmann::json> rows;
  for (const auto& row : j["rows"]) rows[row["kernel"].get<std::string>()] = row;
  EXPECT_EQ(rows.size(), 1u + 5u * 5u);  // direct, and 5 tiles × {fp32, once, U split, V split, both split}
  const auto products = [&](const std::string& k) { return rows.at(k)["products_per_output"].get<double>(); };
  const auto worst = [&](const std::string& k) {
    return std::max(rows.at(k)["conv_err_over_rms"].get<double>(), rows.at(k)["deconv_err_over_rms"].get<double>());
  };
  EXPECT_DOUBLE_EQ(products("direct, x and w in bf16"), 9);
  EXPECT_DOUBLE_EQ(products("F(2x2,3x3), U, V in bf16"), 4);
  EXPECT_DOUBLE_EQ(products("F(2x2,3x3), U in bf16, V split"), 8);
  EXPECT_DOUBLE_EQ(products("F(4x4,3x3), U, V split"), 6.75);
  EXPECT_DOUBLE_EQ(products("F(6x6,3x3), fp32"), 64.0 / 36.0);
  // The direct kernel meets its bound on the test's draws; F(2×2) rounded once errs more; F(4×4) rounded once is
  // far past both bounds; both split, it is far inside them.
  EXPECT_LE(worst("direct, x and w in bf16"), rcac::nn::accuracy::kBf16ForwardBound);
  EXPECT_GT(worst("F(2x2,3x3), U, V in bf16"), worst("direct, x and w in bf16"));
  EXPECT_GT(worst("F(4x4,3x3), U, V in bf16"), 10 * rcac::nn::accuracy::kBf16WinogradForwardBound);
  EXPECT_LT(worst("F(4x4,3x3), U, V split"), 0.1 * rcac::nn::accuracy::kBf16ForwardBound);
}

TEST(WinogradError, RefusesABadSeedCount) {
  const auto r = rcac::testing::run_command(std::string(RCAC_BENCH_BIN) + " winograd-error --seeds 0 2>&1");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.out.find("--seeds"), std::string::npos) << r.out;
}

}  // namespace
