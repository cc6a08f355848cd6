// format_test.cpp — the tools' console formatting: counts with thousands separators, durations, and paths quoted
// as shell words.
#include "tools/cli/format.h"

#include <gtest/gtest.h>

namespace rcac::tools {
namespace {

TEST(Format, CountsGetACommaEveryThreeDigitsFromTheRight) {
  EXPECT_EQ(with_commas(0), "0");
  EXPECT_EQ(with_commas(999), "999");
  EXPECT_EQ(with_commas(1000), "1,000");
  EXPECT_EQ(with_commas(20288), "20,288");
  EXPECT_EQ(with_commas(1234567), "1,234,567");
  EXPECT_EQ(with_commas(18446744073709551615ull), "18,446,744,073,709,551,615");
}

TEST(Format, DurationsInHoursMinutesSecondsAndUnknownAsAQuestionMark) {
  EXPECT_EQ(fmt_duration(3725), "1h02m05s");
  EXPECT_EQ(fmt_duration(-1), "?");
  EXPECT_EQ(fmt_duration(1e9), "?");
}

TEST(Format, APathIsQuotedOnlyWhereTheShellWouldSplitOrExpandIt) {
  EXPECT_EQ(shell_quoted("/home/me/runs/cartpole-rcac-s1"), "/home/me/runs/cartpole-rcac-s1");
  EXPECT_EQ(shell_quoted("/home/me/my runs/x"), "'/home/me/my runs/x'");
  EXPECT_EQ(shell_quoted("/tmp/it's"), "'/tmp/it'\\''s'");
  EXPECT_EQ(shell_quoted("/tmp/$HOME"), "'/tmp/$HOME'");
  EXPECT_EQ(shell_quoted(""), "''");
}

}  // namespace
}  // namespace rcac::tools
