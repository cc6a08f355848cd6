// coverage_test.cpp — the coverage grid on hand-made states: cells counted by hand for cartpole (edges, angle
// wrap, clamping), ball_in_cup's relative coordinates, finger's 3-D grid, and the per-policy counts.
#include "common/coverage.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace rcac {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;

TEST(Coverage, CartpoleCellsAreCountedAsByHand) {
  const CoverageSpec& s = coverage_spec("cartpole_swingup");
  ASSERT_EQ(s.cells(), 400);  // 20 cart bins of 0.18 m × 20 pole bins of 18°
  // cart 0.0 → bin 10; pole 0 → bin 10 → cell 10·20 + 10.
  const float a[2] = {0.0f, 0.0f};
  EXPECT_EQ(coverage_cell(s, a), 210);
  // cart −1.8 → bin 0 (lower edge); pole −π+0.01 → bin 0.
  const float b[2] = {-1.8f, -kPi + 0.01f};
  EXPECT_EQ(coverage_cell(s, b), 0);
  // pole 2π + 0.05 wraps to 0.05 → bin 10; cart 5 (outside) → clamped to bin 19.
  const float c[2] = {5.0f, 2 * kPi + 0.05f};
  EXPECT_EQ(coverage_cell(s, c), 19 * 20 + 10);
  // cart 0.17 → bin 10 (0.17 + 1.8 = 1.97 / 0.18 = 10.9); pole 0.3 rad → (0.3 + π) / (π/10) = 10.95 → bin 10.
  const float d[2] = {0.17f, 0.3f};
  EXPECT_EQ(coverage_cell(s, d), 210);

  CoverageGrid g(s);
  g.add(a, ActionSource::kRandom);
  g.add(d, ActionSource::kTask);        // same cell as a
  g.add(b, ActionSource::kCurious);
  g.add(c, ActionSource::kCurious);
  g.add(c, ActionSource::kTask);
  EXPECT_EQ(g.states(), 5u);
  EXPECT_EQ(g.visited_all(), 3);      // cells 210, 0, 390
  EXPECT_EQ(g.visited_task(), 2);     // 210, 390
  EXPECT_EQ(g.visited_curious(), 2);  // 0, 390
  EXPECT_DOUBLE_EQ(g.share_all(), 3.0 / 400);
  EXPECT_DOUBLE_EQ(g.share_curious(), 2.0 / 400);
}

TEST(Coverage, BallInCupIsMeasuredFromTheCupsStringAnchor) {
  const CoverageSpec& s = coverage_spec("ball_in_cup_catch");
  ASSERT_EQ(s.qpos_size, 4);
  // Cup moved to (0.1, 0.05); ball hanging 0.25 m below the anchor at x 0.1: ball_z = 0.05 + 0.292 − 0.25.
  const float q[4] = {0.1f, 0.05f, 0.1f, 0.05f + 0.292f - 0.25f};
  EXPECT_NEAR(coverage_coordinate(s.axes[0], q), 0.0, 1e-6);
  EXPECT_NEAR(coverage_coordinate(s.axes[1], q), -0.25, 1e-6);
  // x bin 10 (0.3 / 0.03), z bin 1 (0.05 / 0.03 = 1.67).
  EXPECT_EQ(coverage_cell(s, q), 10 * 20 + 1);
}

TEST(Coverage, FingerHasAThreeDimensionalGrid) {
  const CoverageSpec& s = coverage_spec("finger_turn_hard");
  ASSERT_EQ(s.cells(), 1000);
  // proximal −110° → bin 0; distal +110° → bin 9 (clamped upper edge); spinner −π/2 → bin 2 (0.25 · 10 = 2.5).
  const float q[3] = {-110.0f * kPi / 180, 110.0f * kPi / 180, -kPi / 2};
  EXPECT_EQ(coverage_cell(s, q), 0 * 100 + 9 * 10 + 2);
}

TEST(Coverage, AnUnknownTaskIsRefusedNamingTheValidOnes) {
  try {
    coverage_spec("walker_walk");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("walker_walk"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("reacher_hard"), std::string::npos);
  }
}

}  // namespace
}  // namespace rcac
