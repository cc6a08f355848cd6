// inspect_view_test.cpp — rcac-inspect's text of a diagnostics.csv row: π_cure's columns shown where π_cure took
// transitions, a dash where it took none (sac_ae), and as they are for files older than the sample counts.
#include "tools/inspect/inspect_view.h"

#include <gtest/gtest.h>

#include <string>

namespace rcac::tools {
namespace {

nlohmann::json row(double coverage_cure, double n_cure) {
  return {{"env_steps", 2500.0},  {"coverage", 0.5},     {"coverage_task", 0.25}, {"coverage_cure", coverage_cure},
          {"probe_error", 0.001}, {"rcure_task", 0.002}, {"rcure_cure", 0.003},   {"rcure_random", 0.004},
          {"n_cure", n_cure}};
}

TEST(InspectView, DiagnosticsShowPiCureOnlyWhereItTookTransitions) {
  const std::string sac_ae = render_diagnostics(row(0, 0));
  EXPECT_NE(sac_ae.find("(π_task 0.250, π_cure —)"), std::string::npos) << sac_ae;
  EXPECT_NE(sac_ae.find("π_cure —  random 0.00400"), std::string::npos) << sac_ae;
  const std::string rcac = render_diagnostics(row(0.125, 7));
  EXPECT_NE(rcac.find("π_cure 0.125)"), std::string::npos) << rcac;
  EXPECT_NE(rcac.find("π_cure 0.00300  random"), std::string::npos) << rcac;
  nlohmann::json old = row(0, 0);
  old.erase("n_cure");  // written before the counts existed: no way to tell, so the numbers
  EXPECT_NE(render_diagnostics(old).find("π_cure 0.000)"), std::string::npos) << render_diagnostics(old);
}

TEST(InspectView, NoDiagnosticsRowRendersNothing) {
  EXPECT_EQ(render_diagnostics(nullptr), "");
  EXPECT_EQ(render_diagnostics(nlohmann::json::object()), "");
}

}  // namespace
}  // namespace rcac::tools
