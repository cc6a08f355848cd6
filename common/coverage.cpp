// coverage.cpp — the per-task projections (ranges from the models' joint limits and geometry) and the grid count.
#include "common/coverage.h"

#include <algorithm>
#include <cmath>
#include <numbers>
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
          {"ball_in_cup_catch", 4, {ball_x, ball_z}},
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
  uint8_t& c = seen_[static_cast<size_t>(coverage_cell(spec_, qpos))];
  ++states_;
  if (!(c & 1)) c |= 1, ++all_;
  if (source == ActionSource::kTask && !(c & 2)) c |= 2, ++task_;
  if (source == ActionSource::kCurious && !(c & 4)) c |= 4, ++cure_;
}

}  // namespace rcac
