// action_source.h — which policy chose an action: kept with every replay transition so the diagnostics can count
// coverage and r_cure per policy. A header of one enum; never grows logic.
#pragma once

#include <cstdint>

namespace rcac {

enum class ActionSource : uint8_t { kRandom = 0, kTask = 1, kCurious = 2 };  // kRandom: the init_steps warm-up

}  // namespace rcac
