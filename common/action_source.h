// action_source.h — which policy chose an action: kept with every replay transition so the diagnostics can count
// coverage and r_cure per policy. A header of one enum; never grows logic.
#pragma once

#include <cstdint>

namespace rcac {

// kRandom: the init_steps warm-up. kReset is no action: the class the diagnostics give an observation that is an
// episode's first state (no policy led to it); a replay slot never stores it.
enum class ActionSource : uint8_t { kRandom = 0, kTask = 1, kCurious = 2, kReset = 3 };
inline constexpr int kActionSources = 4;

}  // namespace rcac
