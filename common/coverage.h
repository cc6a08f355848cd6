// coverage.h — the curiosity diagnostics' view of a task's state: a fixed projection of the physics positions
// (qpos) onto 2–3 physically meaningful coordinates with fixed ranges and a fixed grid over them, and a count of
// the grid cells a set of states has visited (all of them, and those each policy took). Pure data and arithmetic:
// never touches MuJoCo, shared memory or files.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "common/action_source.h"

namespace rcac {

struct CoverageAxis {
  std::string name;   // e.g. "pole_angle"
  int qpos = 0;       // coordinate = qpos[qpos] − (minus >= 0 ? qpos[minus] : 0) + offset
  int minus = -1;
  double offset = 0;
  double lo = 0, hi = 0;  // the fixed range; values outside are counted in the edge cells
  bool angle = false;     // wrapped into [−π, π) before binning
  int bins = 20;
};

struct CoverageSpec {
  std::string task;
  int qpos_size = 0;  // the task's nq: how many positions a replay slot keeps
  std::vector<CoverageAxis> axes;
  // > 0: no episode reaches coordinates whose Euclidean norm exceeds it (ball_in_cup's 0.3 m string); the grid
  // still spans the square around it, but the probe set draws only inside.
  double max_norm = 0;
  int cells() const;
};

// The projection of one of the seven tasks (throws std::invalid_argument naming the valid ones otherwise).
const CoverageSpec& coverage_spec(std::string_view task);

double coverage_coordinate(const CoverageAxis& a, const float* qpos);
// Whether coordinates (one per axis, in the axes' order) are a state some episode of the task can reach: inside
// every axis's range (which the tests check against the model's joint limits) and inside max_norm.
bool coverage_reachable(const CoverageSpec& s, const double* coords);
// The grid cell of a state (row-major over the axes, the first axis slowest).
int coverage_cell(const CoverageSpec& s, const float* qpos);

// Cells visited by all the states added, and by those whose action came from π_task and from π_cure; the cells
// only one of the two policies visited; and both policies' coverage at an equal number of transitions.
class CoverageGrid {
 public:
  explicit CoverageGrid(const CoverageSpec& s);
  void add(const float* qpos, ActionSource source);
  int cells() const { return static_cast<int>(seen_.size()); }
  int visited_all() const { return all_; }
  int visited_task() const { return task_; }
  int visited_curious() const { return cure_; }
  int visited_task_only() const;     // cells π_task's transitions visited and π_cure's did not
  int visited_curious_only() const;  // and the other way round
  uint64_t states() const { return states_; }
  uint64_t states_task() const { return task_cells_.size(); }
  uint64_t states_curious() const { return cure_cells_.size(); }
  double share_all() const { return static_cast<double>(all_) / cells(); }
  double share_task() const { return static_cast<double>(task_) / cells(); }
  double share_curious() const { return static_cast<double>(cure_) / cells(); }
  double share_task_only() const { return static_cast<double>(visited_task_only()) / cells(); }
  double share_curious_only() const { return static_cast<double>(visited_curious_only()) / cells(); }

  // Both policies' shares at an equal number of transitions n = min(states_task, states_curious): the larger set is
  // subsampled to n without replacement (a partial Fisher–Yates shuffle from `seed`, the same draw on every
  // machine), the smaller taken whole. n = 0: both shares 0.
  struct Matched {
    uint64_t n = 0;
    double task = 0, cure = 0;
  };
  Matched matched(uint64_t seed) const;

  // "π_cure goes where π_task does not", tested against chance. Each of `draws` draws subsamples both policies to
  // n = min(states_task, states_curious) transitions (the smaller set whole, the larger without replacement) and
  // counts the cells only one of the two subsamples visited; task / cure are the mean shares over the draws and
  // cure_sd their std (population). The null, like for like: the policy labels drawn at random among the pooled
  // transitions (the same counts per policy), then the same mean over `draws` subsample draws, for each of `draws`
  // shuffles; cure_null is the shuffles' mean, and cure_p the one-sided permutation p-value of `cure` against them,
  // (1 + #{shuffles ≥ cure}) / (1 + draws) compared in whole cells (ties exact): ≥ 1/21 at 20 draws, about uniform
  // on {1/21, …, 1} where both policies draw their states from one distribution. Seeds derive from `seed` (the same
  // draws on every machine). n = 0: all shares 0 and p 1.
  struct Exclusive {
    uint64_t n = 0;
    int draws = 0;
    double task = 0, cure = 0, cure_sd = 0;
    double cure_null = 0, cure_p = 1;
  };
  Exclusive exclusive(uint64_t seed, int draws = 20) const;

 private:
  double share_of(const std::vector<int>& of, uint64_t n, uint64_t seed) const;
  const CoverageSpec& spec_;
  std::vector<uint8_t> seen_;  // bit 0: any, bit 1: π_task, bit 2: π_cure
  std::vector<int> task_cells_, cure_cells_;  // the cell of every transition of each policy, in the order added
  int all_ = 0, task_ = 0, cure_ = 0;
  uint64_t states_ = 0;
};

}  // namespace rcac
