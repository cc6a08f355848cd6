// diagnostics.h — the curiosity diagnostics of a pixel run (diagnostics.csv, one row per evaluation): the share of
// the task's coverage grid the replay has visited (all transitions, π_task's, π_cure's, the cells only one of them
// visited, both at an equal number of transitions), the RAE's objective on a fixed probe set of observations, and
// r_cure by who led to the observation, averaged since the previous row. Reads the replay as a sequence-word reader
// (never writes it) and changes no network.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

#include "common/coverage.h"
#include "ipc/replay.h"
#include "learner/rcac_update.h"
#include "learner/rcure_window.h"

namespace rcac::learner {

// Every transition the replay holds now (each lane's ring window; slots mid-write are left out), counted on the
// task's grid by the positions each slot keeps. Throws std::invalid_argument if the replay keeps none.
CoverageGrid replay_coverage(const ipc::Replay& replay, const CoverageSpec& spec);

struct DiagnosticsRow {
  int64_t env_steps = 0, agent_steps = 0, updates = 0;
  uint64_t transitions = 0;  // states counted for the coverage
  uint64_t states_task = 0, states_cure = 0;  // of them, those π_task's / π_cure's actions led to
  double coverage_all = 0, coverage_task = 0, coverage_cure = 0;  // shares of the grid's cells, 0..1
  double coverage_task_only = 0, coverage_cure_only = 0;  // cells one policy visited and the other did not
  CoverageGrid::Matched matched;  // both policies at an equal number of transitions (kMatchedSeed)
  CoverageGrid::Exclusive exclusive;  // the matched exclusive shares over 20 draws and their permutation test
  double probe_error = 0;
  double probe_floor = 0;  // the dither floor of J (rae_dither_floor): no probe error goes below it
  RcureBySource rcure;     // summed over the updates since the previous row
  RcureWindow::Source rcure_states[kActionSources];  // per source: distinct states behind the means, their SEs
};

// The fixed seed of the matched-coverage subsample: every row of every run draws the same way.
inline constexpr uint64_t kMatchedSeed = 0x5EEDC0DEull;

// The row at one evaluation point: the replay's coverage on the task's grid, the RAE's error on the probe set
// (n_probe stacked observations; none: 0) and r_cure by source from `window`, which it empties (a window whose
// per-state part is incomplete, after a resume from an older checkpoint, gives NaN standard errors).
DiagnosticsRow take_diagnostics(const ipc::Replay& replay, const std::string& task, RcacLearner& learner,
                                const uint8_t* probe, int n_probe, RcureWindow& window);
// THE rule for "did π_cure act" (written into diagnostics.csv as cure_acted, which every reader uses — rcac-inspect,
// rcac-compare, rcac-plot): π_cure led to some transition the replay holds, or to some sampled o. Never in sac_ae,
// whose π_cure columns are 0 meaning "none", not "covers nothing".
bool curious_acted(const DiagnosticsRow& r);
// One log line of a row; π_cure's coverage is "—" where it took no transition.
std::string describe(const DiagnosticsRow& r);

class DiagnosticsCsv {
 public:
  // Appends to path; a file of other columns (an older rcac's) is first renamed to <name>.v1.csv.
  explicit DiagnosticsCsv(const std::string& path);
  ~DiagnosticsCsv();
  DiagnosticsCsv(const DiagnosticsCsv&) = delete;
  DiagnosticsCsv& operator=(const DiagnosticsCsv&) = delete;
  void add(const DiagnosticsRow& r);
  static const char* header();

 private:
  FILE* f_ = nullptr;
};

}  // namespace rcac::learner
