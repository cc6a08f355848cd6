// probe_set_test.cpp — the probe set is a function of the task alone (same bytes for two runs of a task whatever
// their seed or mode), differs between tasks, and holds distinct rendered states, each stacked as after a reset.
#include "actor/probe_set.h"

#include <gtest/gtest.h>

#include <cstring>
#include <set>
#include <string>

namespace rcac {
namespace {

TrainConfig cfg(const std::string& task, int64_t seed, const std::string& mode) {
  TrainConfig c;
  c.task = task, c.seed = seed, c.mode = mode;
  c.image_size = 64;
  return c;
}

TEST(ProbeSet, IsTheSameBytesForEveryRunOfATask) {
  const auto a = make_probe_set(cfg("cartpole_swingup", 1, "rcac"), 16);
  const auto b = make_probe_set(cfg("cartpole_swingup", 7, "sac_ae"), 16);
  ASSERT_EQ(a.size(), 16u * 9 * 64 * 64);
  EXPECT_EQ(a, b);
  const auto other = make_probe_set(cfg("reacher_hard", 1, "rcac"), 16);
  EXPECT_NE(a, other);
}

TEST(ProbeSet, HoldsDistinctStatesEachStackedAsAfterAReset) {
  const int n = 12;
  const auto p = make_probe_set(cfg("finger_turn_hard", 1, "rcac"), n);
  const size_t fb = 3 * 64 * 64;
  std::set<std::string> frames;
  for (int i = 0; i < n; ++i) {
    const uint8_t* o = p.data() + i * 3 * fb;
    EXPECT_EQ(std::memcmp(o, o + 2 * fb, fb), 0) << i;
    EXPECT_EQ(std::memcmp(o + fb, o + 2 * fb, fb), 0) << i;
    frames.insert(std::string(reinterpret_cast<const char*>(o), fb));
  }
  EXPECT_EQ(frames.size(), static_cast<size_t>(n));
}

TEST(ProbeSet, AStateModeConfigIsRefused) {
  EXPECT_THROW(make_probe_set(cfg("cartpole_swingup", 1, "state"), 4), std::invalid_argument);
}

}  // namespace
}  // namespace rcac
