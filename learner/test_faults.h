// test_faults.h — test-only fault switches, read from the environment, so that the multi-rank tests can make one
// rank fail at a chosen point of a real run: RCAC_TEST_FAULT_CHECKPOINT="<dir suffix>@<update>" makes every
// checkpoint write from that update on fail in a run directory ending in the suffix (e.g. "rank-1@150");
// RCAC_TEST_FAULT_NAN_REWARD="<rank>@<update>" puts a NaN into that rank's batch reward at that update. Nothing
// else reads these variables, and no user setting ever sets them: unset, every function here does nothing.
#pragma once

#include <cstdint>
#include <cstdlib>
#include <string>

#include "learner/checkpoint.h"

namespace rcac::learner::test_faults {

// "<text>@<number>" of a variable: false if it is unset or not of that form.
inline bool read(const char* var, std::string* text, int64_t* number) {
  const char* v = std::getenv(var);
  if (!v) return false;
  const std::string s(v);
  const size_t at = s.rfind('@');
  if (at == std::string::npos) return false;
  *text = s.substr(0, at);
  try {
    *number = std::stoll(s.substr(at + 1));
  } catch (const std::exception&) {
    return false;
  }
  return true;
}

inline void maybe_fail_checkpoint(const std::string& dir, int64_t update) {
  std::string suffix;
  int64_t from = 0;
  if (!read("RCAC_TEST_FAULT_CHECKPOINT", &suffix, &from) || update < from) return;
  if (dir.size() >= suffix.size() && dir.compare(dir.size() - suffix.size(), suffix.size(), suffix) == 0)
    throw CheckpointError("cannot write the checkpoint of update " + std::to_string(update) + " in " + dir +
                          " (RCAC_TEST_FAULT_CHECKPOINT, a test's fault switch)");
}

inline bool nan_reward_now(int rank, int64_t update) {
  std::string r;
  int64_t at = 0;
  return read("RCAC_TEST_FAULT_NAN_REWARD", &r, &at) && at == update && r == std::to_string(rank);
}

}  // namespace rcac::learner::test_faults
