// coverage.cpp — the per-task projections (ranges from the models' joint limits and geometry) and the grid count.
#include "common/coverage.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

namespace rcac {

namespace {
constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

// cartpole qpos: slider, hinge_1 (rails ±1.8 m). reacher: shoulder (free), wrist (±160°). ball_in_cup: cup_x,
// cup_z, ball_x, ball_z; the ball relative to the cup's string anchor (ball body at z 0.2, anchor at 0.6 − 0.108),
// within the 0.3 m string. finger: proximal, distal (±110°), hinge of the spinner (free).
std::vector<CoverageSpec> make_specs() {
  const CoverageAxis cart{"cart_position", 0, -1, 0, -1.8, 1.8, false, 20};
  const CoverageAxis pole{"pole_angle", 1, -1, 0, -kPi, kPi, true, 20};
  const CoverageAxis shoulder{"shoulder_angle", 0, -1, 0, -kPi, kPi, true, 20};
  const CoverageAxis wrist{"wrist_angle", 1, -1, 0, -160 * kDeg, 160 * kDeg, false, 20};
  const CoverageAxis ball_x{"ball_x_from_cup", 2, 0, 0, -0.3, 0.3, false, 20};
  const CoverageAxis ball_z{"ball_z_from_cup", 3, 1, 0.2 - (0.6 - 0.108), -0.3, 0.3, false, 20};
  const CoverageAxis proximal{"proximal_angle", 0, -1, 0, -110 * kDeg, 110 * kDeg, false, 10};
  const CoverageAxis distal{"distal_angle", 1, -1, 0, -110 * kDeg, 110 * kDeg, false, 10};
  const CoverageAxis spinner{"spinner_angle", 2, -1, 0, -kPi, kPi, true, 10};
  return {{"cartpole_swingup", 2, {cart, pole}},
          {"reacher_easy", 2, {shoulder, wrist}},
          {"reacher_hard", 2, {shoulder, wrist}},
          {"ball_in_cup_catch", 4, {ball_x, ball_z}, 0.3},
          {"finger_spin", 3, {proximal, distal, spinner}},
          {"finger_turn_easy", 3, {proximal, distal, spinner}},
          {"finger_turn_hard", 3, {proximal, distal, spinner}}};
}
}  // namespace

int CoverageSpec::cells() const {
  int n = 1;
  for (const auto& a : axes) n *= a.bins;
  return n;
}

const CoverageSpec& coverage_spec(std::string_view task) {
  static const std::vector<CoverageSpec> specs = make_specs();
  for (const auto& s : specs)
    if (s.task == task) return s;
  std::string list;
  for (const auto& s : specs) list += (list.empty() ? "" : ", ") + s.task;
  throw std::invalid_argument("no coverage projection for task '" + std::string(task) + "'; tasks: " + list);
}

double coverage_coordinate(const CoverageAxis& a, const float* qpos) {
  double v = static_cast<double>(qpos[a.qpos]) - (a.minus >= 0 ? static_cast<double>(qpos[a.minus]) : 0.0) + a.offset;
  if (a.angle) v = std::remainder(v, 2 * kPi);  // [−π, π]
  return v;
}

bool coverage_reachable(const CoverageSpec& s, const double* coords) {
  double norm2 = 0;
  for (size_t i = 0; i < s.axes.size(); ++i) {
    if (coords[i] < s.axes[i].lo || coords[i] > s.axes[i].hi) return false;
    norm2 += coords[i] * coords[i];
  }
  return s.max_norm <= 0 || norm2 <= s.max_norm * s.max_norm;
}

int coverage_cell(const CoverageSpec& s, const float* qpos) {
  int cell = 0;
  for (const auto& a : s.axes) {
    const double t = (coverage_coordinate(a, qpos) - a.lo) / (a.hi - a.lo);
    const int b = std::clamp(static_cast<int>(std::floor(t * a.bins)), 0, a.bins - 1);
    cell = cell * a.bins + b;
  }
  return cell;
}

CoverageGrid::CoverageGrid(const CoverageSpec& s) : spec_(s), seen_(static_cast<size_t>(s.cells()), 0) {}

void CoverageGrid::add(const float* qpos, ActionSource source) {
  const int cell = coverage_cell(spec_, qpos);
  uint8_t& c = seen_[static_cast<size_t>(cell)];
  ++states_;
  if (!(c & 1)) c |= 1, ++all_;
  if (source == ActionSource::kTask) {
    task_cells_.push_back(cell);
    if (!(c & 2)) c |= 2, ++task_;
  }
  if (source == ActionSource::kCurious) {
    cure_cells_.push_back(cell);
    if (!(c & 4)) c |= 4, ++cure_;
  }
}

int CoverageGrid::visited_task_only() const {
  return static_cast<int>(std::count_if(seen_.begin(), seen_.end(), [](uint8_t c) { return (c & 6) == 2; }));
}

int CoverageGrid::visited_curious_only() const {
  return static_cast<int>(std::count_if(seen_.begin(), seen_.end(), [](uint8_t c) { return (c & 6) == 4; }));
}

namespace {
// Shuffles the first n places of pool (a partial Fisher–Yates shuffle: they become a uniform subsample).
void shuffle_front(std::vector<int>& pool, uint64_t n, std::mt19937_64& rng) {
  for (uint64_t i = 0; i < n && i + 1 < pool.size(); ++i) std::swap(pool[i], pool[i + rng() % (pool.size() - i)]);
}

// The cells only the first n of a (and not the first n of b) visited, and the other way round.
std::pair<int, int> only_each(const int* a, const int* b, uint64_t n, std::vector<uint8_t>& hit) {
  std::fill(hit.begin(), hit.end(), 0);
  for (uint64_t i = 0; i < n; ++i) hit[static_cast<size_t>(a[i])] |= 1;
  for (uint64_t i = 0; i < n; ++i) hit[static_cast<size_t>(b[i])] |= 2;
  int only_a = 0, only_b = 0;
  for (uint8_t h : hit) only_a += h == 1, only_b += h == 2;
  return {only_a, only_b};
}
}  // namespace

double CoverageGrid::share_of(const std::vector<int>& of, uint64_t n, uint64_t seed) const {
  std::vector<uint8_t> hit(seen_.size(), 0);
  int visited = 0;
  auto mark = [&](int cell) {
    if (!hit[static_cast<size_t>(cell)]) hit[static_cast<size_t>(cell)] = 1, ++visited;
  };
  if (n >= of.size()) {
    for (int cell : of) mark(cell);
  } else {
    std::vector<int> pool(of);
    std::mt19937_64 rng(seed);
    shuffle_front(pool, n, rng);  // n < pool.size(): the same draws as a loop of n swaps
    for (uint64_t i = 0; i < n; ++i) mark(pool[i]);
  }
  return static_cast<double>(visited) / cells();
}


CoverageGrid::Exclusive CoverageGrid::exclusive(uint64_t seed, int draws) const {
  Exclusive e;
  e.n = std::min(task_cells_.size(), cure_cells_.size());
  e.draws = draws;
  if (e.n == 0 || draws <= 0) return e;
  std::vector<uint8_t> hit(seen_.size());
  const double cells_d = cells();
  // The statistic, in cells summed over `draws` subsample draws (integers: ties between the observed and a shuffle
  // are exact): only-π_task and only-π_cure counts of the groups task / cure, each subsampled to n per draw.
  std::vector<int> a, b;
  auto statistic = [&](const std::vector<int>& task, const std::vector<int>& cure, std::mt19937_64& rng,
                       std::vector<double>* per_draw) {
    a = task, b = cure;
    int64_t only_task = 0, only_cure = 0;
    for (int k = 0; k < draws; ++k) {
      shuffle_front(a, e.n, rng);
      shuffle_front(b, e.n, rng);
      const auto [t, c] = only_each(a.data(), b.data(), e.n, hit);
      only_task += t, only_cure += c;
      if (per_draw) per_draw->push_back(c / cells_d);
    }
    return std::pair<int64_t, int64_t>{only_task, only_cure};
  };
  std::vector<double> observed;
  std::mt19937_64 rng(seed);
  const auto [t, c] = statistic(task_cells_, cure_cells_, rng, &observed);
  e.task = static_cast<double>(t) / (cells_d * draws);
  e.cure = static_cast<double>(c) / (cells_d * draws);
  for (double v : observed) e.cure_sd += (v - e.cure) * (v - e.cure) / draws;
  e.cure_sd = std::sqrt(e.cure_sd);
  // The null, like for like: π_cure's label on cure_cells_.size() of the pooled transitions drawn at random, π_task's
  // on the rest, then the same statistic (the same `draws` subsample draws) on that labelling; `draws` shuffles.
  std::vector<int> pooled(task_cells_), as_task, as_cure;
  pooled.insert(pooled.end(), cure_cells_.begin(), cure_cells_.end());
  int at_least = 0;
  for (int k = 0; k < draws; ++k) {
    std::mt19937_64 shuffle(seed + 1 + static_cast<uint64_t>(k));
    shuffle_front(pooled, pooled.size(), shuffle);
    as_cure.assign(pooled.begin(), pooled.begin() + static_cast<std::ptrdiff_t>(cure_cells_.size()));
    as_task.assign(pooled.begin() + static_cast<std::ptrdiff_t>(cure_cells_.size()), pooled.end());
    const int64_t null_cure = statistic(as_task, as_cure, shuffle, nullptr).second;
    e.cure_null += static_cast<double>(null_cure) / (cells_d * draws) / draws;
    at_least += null_cure >= c;
  }
  e.cure_p = (1.0 + at_least) / (1.0 + draws);
  return e;
}

CoverageGrid::Matched CoverageGrid::matched(uint64_t seed) const {
  Matched m;
  m.n = std::min(task_cells_.size(), cure_cells_.size());
  if (m.n == 0) return m;
  m.task = share_of(task_cells_, m.n, seed);
  m.cure = share_of(cure_cells_, m.n, seed);
  return m;
}

}  // namespace rcac
