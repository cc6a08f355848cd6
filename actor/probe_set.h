// probe_set.h — the held-out observations of the curiosity diagnostics: kProbeSize stacked observations rendered
// from reachable states drawn uniformly over the task's coverage ranges (common/coverage.h), with the task's own seed, so
// every run of a task (any mode, any run seed) gets the same bytes. Renders with its own environment; never steps
// physics and never touches a run's environment or replay.
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

#include <mujoco/mujoco.h>

#include "common/config.h"

namespace rcac {

inline constexpr int kProbeSize = 256;

uint32_t probe_seed(std::string_view task);  // a fixed function of the task's name
// [n][frame_stack·3][H][W] uint8 (the frame repeated frame_stack times, as after a reset), at the config's image
// size, render quality and camera. Pixel configs only (throws std::invalid_argument otherwise).
std::vector<uint8_t> make_probe_set(const TrainConfig& c, int n = kProbeSize);
// The coverage coordinates of the probe states (n rows of one value per axis of coverage_spec(task)): uniform over
// the axes' ranges, drawn again where coverage_reachable says no episode gets there or where, set in the model,
// some contact penetrates deeper than its margin (deepest_penetration > 0). make_probe_set renders these.
std::vector<std::vector<double>> probe_coordinates(std::string_view task, int n = kProbeSize);
// The deepest penetration of the model's current contacts (d's contact list after mj_forward) beyond each contact's
// margin, −dist − includemargin, in metres; 0 where none penetrates.
double deepest_penetration(const mjModel* m, const mjData* d);

}  // namespace rcac
