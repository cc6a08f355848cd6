// coverage_test.cpp — the coverage grid on hand-made states: cells counted by hand for cartpole (edges, angle
// wrap, clamping), ball_in_cup's relative coordinates, finger's 3-D grid, the per-policy counts, the cells only one
// policy visited and both policies' coverage at an equal number of transitions; the matched exclusive shares over 20
// draws and their permutation test against shuffled labels (about uniform p under the null, its floor for disjoint
// states).
#include "common/coverage.h"

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <cmath>
#include <numbers>
#include <random>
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

// Cells (cart bin, pole bin 10): π_task visits 0, 0, 0, 0, 1; π_cure visits 1, 2 — only π_task: cell 0; only π_cure:
// cell 2; at 2 transitions each π_cure covers 2 cells and π_task at most 2 (1 or 2, by the fixed draw).
TEST(Coverage, ExclusiveAndMatchedCoverageAreCountedAsByHand) {
  const CoverageSpec& s = coverage_spec("cartpole_swingup");
  auto at_cart_bin = [](int bin) { return std::array<float, 2>{-1.8f + 0.18f * static_cast<float>(bin) + 0.09f, 0}; };
  CoverageGrid g(s);
  for (int bin : {0, 0, 0, 0, 1}) g.add(at_cart_bin(bin).data(), ActionSource::kTask);
  for (int bin : {1, 2}) g.add(at_cart_bin(bin).data(), ActionSource::kCurious);
  g.add(at_cart_bin(3).data(), ActionSource::kRandom);  // neither policy's
  EXPECT_EQ(g.states(), 8u);
  EXPECT_EQ(g.states_task(), 5u);
  EXPECT_EQ(g.states_curious(), 2u);
  EXPECT_EQ(g.visited_task_only(), 1);
  EXPECT_EQ(g.visited_curious_only(), 1);
  EXPECT_DOUBLE_EQ(g.share_curious_only(), 1.0 / 400);
  const CoverageGrid::Matched m = g.matched(7);
  EXPECT_EQ(m.n, 2u);
  EXPECT_DOUBLE_EQ(m.cure, 2.0 / 400);  // the smaller set, whole
  EXPECT_TRUE(m.task == 1.0 / 400 || m.task == 2.0 / 400) << m.task;
  EXPECT_LE(m.task, g.share_task());
  // The draw depends only on the seed: the same twice.
  EXPECT_EQ(g.matched(7).task, m.task);
  // Over seeds, π_task's subsample of 2 lands in both its cells only when it draws the one transition in cell 1
  // (1 − C(4,2)/C(5,2) = 40 % of draws): both outcomes occur.
  int both = 0;
  for (uint64_t seed = 0; seed < 200; ++seed) both += g.matched(seed).task == 2.0 / 400;
  EXPECT_GT(both, 40);
  EXPECT_LT(both, 120);
  // No π_cure transition: nothing to match.
  CoverageGrid none(s);
  none.add(at_cart_bin(0).data(), ActionSource::kTask);
  EXPECT_EQ(none.matched(7).n, 0u);
  EXPECT_EQ(none.matched(7).task, 0.0);
  EXPECT_EQ(none.visited_task_only(), 1);
}

// The matched exclusive shares by hand: π_task in cells 0 and 1 (four and one transitions), π_cure in 1 and 2: at
// n = 2, π_cure (whole) visits {1, 2}; π_task's pair is {0, 0} (60 % of draws: only π_task 1 cell, only π_cure 2) or
// {0, 1} (40 %: one each).
TEST(Coverage, MatchedExclusiveSharesAreMeansOverTwentyDrawsAsByHand) {
  const CoverageSpec& s = coverage_spec("cartpole_swingup");
  auto at_cart_bin = [](int bin) { return std::array<float, 2>{-1.8f + 0.18f * static_cast<float>(bin) + 0.09f, 0}; };
  CoverageGrid g(s);
  for (int bin : {0, 0, 0, 0, 1}) g.add(at_cart_bin(bin).data(), ActionSource::kTask);
  for (int bin : {1, 2}) g.add(at_cart_bin(bin).data(), ActionSource::kCurious);
  const CoverageGrid::Exclusive e = g.exclusive(7);
  EXPECT_EQ(e.n, 2u);
  EXPECT_EQ(e.draws, 20);
  // Each draw: only-π_task 1 cell, only-π_cure 2 ({0,0}) or 1 ({0,1}): the two means move together.
  EXPECT_DOUBLE_EQ(e.task, 1.0 / 400);
  const double share_pairs_00 = (e.cure * 400 - 1);  // the share of draws with {0, 0}
  EXPECT_GT(share_pairs_00, 0.2);
  EXPECT_LT(share_pairs_00, 0.95);
  EXPECT_NEAR(e.cure_sd * 400, std::sqrt(share_pairs_00 * (1 - share_pairs_00)), 1e-9);  // a 0/1 variable's sd
  EXPECT_GE(e.cure_p, 1.0 / 21);
  EXPECT_LE(e.cure_p, 1.0);
  const CoverageGrid::Exclusive again = g.exclusive(7);
  EXPECT_EQ(again.cure, e.cure);
  EXPECT_EQ(again.cure_null, e.cure_null);
  EXPECT_EQ(again.cure_p, e.cure_p);
  CoverageGrid none(s);
  none.add(at_cart_bin(0).data(), ActionSource::kTask);
  const CoverageGrid::Exclusive z = none.exclusive(7);
  EXPECT_EQ(z.n, 0u);
  EXPECT_EQ(z.cure, 0.0);
  EXPECT_EQ(z.cure_p, 1.0);
}

// 800 π_task and 200 π_cure transitions over the 400 cells of cartpole's grid (a uniform draw per transition).
CoverageGrid synthetic_replay(uint64_t seed, bool disjoint, int n_task = 800, int n_cure = 200) {
  const CoverageSpec& s = coverage_spec("cartpole_swingup");
  CoverageGrid g(s);
  std::mt19937_64 rng(seed);
  auto state = [&](int lo_cart_bin, int cart_bins) {
    const int cart = lo_cart_bin + static_cast<int>(rng() % static_cast<uint64_t>(cart_bins));
    const int pole = static_cast<int>(rng() % 20);
    return std::array<float, 2>{-1.8f + 0.18f * static_cast<float>(cart) + 0.09f,
                                -kPi + 2 * kPi / 20 * static_cast<float>(pole) + 0.1f};
  };
  for (int i = 0; i < n_task; ++i) g.add(state(0, disjoint ? 10 : 20).data(), ActionSource::kTask);
  for (int i = 0; i < n_cure; ++i) g.add(state(disjoint ? 10 : 0, disjoint ? 10 : 20).data(), ActionSource::kCurious);
  return g;
}

// Both policies' states from one distribution: the observed only-π_cure share is the null's, and over replays the
// permutation p-values spread over (0, 1] (about uniform). Disjoint halves of the grid: p at its floor 1/21.
TEST(Coverage, TheExclusivePValueIsAboutUniformUnderTheNullAndAtItsFloorForDisjointStates) {
  // Uniform on {1/21, …, 21/21}: mean 0.524, std 0.275, P(p ≤ 5/21) = 5/21. A null of single draws against an
  // observed mean over 20 (the first version) piles p up near the middle: std ≈ 0.14–0.24, few small p.
  double mean_p = 0, sq = 0;
  int small = 0, large = 0;
  constexpr int kReplays = 80;
  for (uint64_t seed = 0; seed < kReplays; ++seed) {
    // reacher-100k's ratio and about its per-cell density (5 208 / 1 292 over 400 cells, halved)
    const CoverageGrid::Exclusive e = synthetic_replay(seed, false, 2600, 650).exclusive(0x5EED + seed);
    EXPECT_EQ(e.n, 650u);
    EXPECT_NEAR(e.cure, e.cure_null, 0.05);
    mean_p += e.cure_p / kReplays, sq += e.cure_p * e.cure_p / kReplays;
    small += e.cure_p <= 5.0 / 21 + 1e-12, large += e.cure_p > 0.75;
  }
  const double sd_p = std::sqrt(sq - mean_p * mean_p);
  std::printf("p over %d replays: mean %.3f, sd %.3f, %d at or below 5/21, %d above 0.75\n", kReplays, mean_p, sd_p,
              small, large);
  EXPECT_GT(mean_p, 0.4);
  EXPECT_LT(mean_p, 0.65);
  EXPECT_GT(sd_p, 0.23);
  EXPECT_GT(small, 10);  // of 80: 19 expected
  EXPECT_LT(small, 32);
  EXPECT_GT(large, 10);
  const CoverageGrid::Exclusive d = synthetic_replay(1, true).exclusive(0x5EED);
  EXPECT_DOUBLE_EQ(d.cure_p, 1.0 / 21);
  EXPECT_GT(d.cure, 0.3);      // ≈ 0.39: 200 draws over π_cure's own 200 cells, none π_task's
  EXPECT_LT(d.cure_null, 0.2); // shuffled labels share the cells
  EXPECT_GT(d.task, 0.3);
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
