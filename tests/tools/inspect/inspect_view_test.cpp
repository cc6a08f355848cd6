// inspect_view_test.cpp — rcac-inspect's text of a diagnostics.csv row: π_cure's columns shown where the learner's
// cure_acted says π_cure acted, a dash where it did not (sac_ae), the older files' rules where that column is
// missing; the exclusive and matched coverage, r_cure by who led to o (whole stack and newest frame), the reset class
// and the dither floor.
#include "tools/inspect/inspect_view.h"

#include <gtest/gtest.h>

#include <cmath>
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

// A row of today's columns: whether π_cure acted is the file's cure_acted, never decided again here.
TEST(InspectView, TheRowsCureActedDecidesAndTheNewColumnsShow) {
  nlohmann::json r = row(0.125, 7);
  r.update({{"rcure_reset", 0.005}, {"n_reset", 2.0}, {"states_task", 900.0}, {"states_cure", 300.0},
            {"coverage_task_only", 0.2}, {"coverage_cure_only", 0.0625}, {"coverage_task_matched", 0.15},
            {"coverage_cure_matched", 0.125}, {"states_matched", 300.0}, {"cure_acted", 1.0},
            {"probe_floor", 8.138e-5}});
  const std::string rcac = render_diagnostics(r);
  EXPECT_NE(rcac.find("probe error 0.00100 (dither floor 8.1e-05)"), std::string::npos) << rcac;
  EXPECT_NE(rcac.find("cells only π_cure visited 0.062, only π_task 0.200; at 300 transitions each: π_task 0.150, "
                      "π_cure 0.125"), std::string::npos) << rcac;
  EXPECT_NE(rcac.find("r_cure by who led to o: π_task 0.00200  π_cure 0.00300  random 0.00400  reset 0.00500"),
            std::string::npos) << rcac;
  EXPECT_EQ(rcac.find("newest frame"), std::string::npos) << rcac;  // a file without the newest-frame columns
  r.update({{"rcure_new_random", 0.0041}, {"rcure_new_task", 0.0021}, {"rcure_new_cure", 0.0091},
            {"rcure_new_reset", 0.0051}});
  const std::string with_new = render_diagnostics(r);
  EXPECT_NE(with_new.find("r_cure on o's newest frame: π_task 0.00210  π_cure 0.00910  random 0.00410  reset 0.00510"),
            std::string::npos) << with_new;
  r["cure_acted"] = 0.0;  // the learner's rule said no: every π_cure number is a dash, whatever the others hold
  const std::string none = render_diagnostics(r);
  EXPECT_NE(none.find("(π_task 0.250, π_cure —)"), std::string::npos) << none;
  EXPECT_NE(none.find("cells only π_cure visited —"), std::string::npos) << none;
  EXPECT_NE(none.find("π_task —, π_cure —"), std::string::npos) << none;
  EXPECT_NE(none.find("π_cure —  random"), std::string::npos) << none;
  EXPECT_NE(none.find("newest frame: π_task 0.00210  π_cure —  random"), std::string::npos) << none;
  EXPECT_NE(none.find("only π_task —;"), std::string::npos) << none;  // without π_cure it is just π_task's coverage
  // The exclusive test and the standard errors over distinct states, where the file has them.
  r["cure_acted"] = 1.0;
  r.update({{"excl_task_matched", 0.21}, {"excl_cure_matched", 0.0425}, {"excl_cure_matched_sd", 0.0031},
            {"excl_cure_null", 0.05}, {"excl_cure_p", 0.619}, {"distinct_task", 700.0}, {"distinct_cure", 250.0},
            {"distinct_random", 1.0}, {"distinct_reset", 40.0}, {"rcure_se_task", 0.0001}, {"rcure_se_cure", 0.0002},
            {"rcure_se_random", std::nan("")}, {"rcure_se_reset", 0.0003}, {"rcure_new_se_task", 0.00011},
            {"rcure_new_se_cure", 0.00021}, {"rcure_new_se_random", std::nan("")}, {"rcure_new_se_reset", 0.00031}});
  const std::string se = render_diagnostics(r);
  EXPECT_NE(se.find("at equal counts (20 draws): only π_cure 0.0425 (sd 0.0031), with shuffled labels 0.0500, p "
                    "0.619; only π_task 0.2100"), std::string::npos) << se;
  EXPECT_NE(se.find("r_cure by who led to o: π_task 0.00200 ± 0.00010 (700 states)  π_cure 0.00300 ± 0.00020 (250 "
                    "states)  random 0.00400  reset 0.00500 ± 0.00030 (40 states)"), std::string::npos) << se;
  EXPECT_NE(se.find("newest frame: π_task 0.00210 ± 0.00011 (700 states)"), std::string::npos) << se;
  // A file of the older labelling says so.
  EXPECT_NE(render_diagnostics(row(0.125, 7)).find("by the action taken at o (older labelling)"), std::string::npos);
}

TEST(InspectView, NoDiagnosticsRowRendersNothing) {
  EXPECT_EQ(render_diagnostics(nullptr), "");
  EXPECT_EQ(render_diagnostics(nlohmann::json::object()), "");
}

}  // namespace
}  // namespace rcac::tools
