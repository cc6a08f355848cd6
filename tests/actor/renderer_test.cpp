// renderer_test.cpp — real OSMesa frames: not constant, different for different states, both sizes and both
// qualities work, and cartpole's pole appears where a pinhole projection of camera 0 puts it (top row first).
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <vector>

#include "actor/environment.h"
#include "actor/renderer.h"

namespace rcac {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::vector<uint8_t> render(Environment& env, Renderer& r) {
  std::vector<uint8_t> f(3 * r.width() * r.height());
  r.render(env.model(), env.data(), f.data());
  return f;
}

int differing_pixels(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b, int plane, int threshold = 8) {
  int n = 0;
  for (int p = 0; p < plane; ++p) {
    int d = 0;
    for (int c = 0; c < 3; ++c) d += std::abs(int(a[c * plane + p]) - int(b[c * plane + p]));
    n += d > threshold;
  }
  return n;
}

TEST(Renderer, FramesAreNotConstantForEveryModelAndQuality) {
  for (const char* task : {"cartpole_swingup", "reacher_easy", "ball_in_cup_catch", "finger_spin"}) {
    for (RenderQuality q : {RenderQuality::kDmc, RenderQuality::kFast}) {
      Environment env(task, 0);
      env.reset();
      Renderer r(env.model(), 84, 84, q);
      const auto f = render(env, r);
      std::set<uint8_t> values(f.begin(), f.end());
      EXPECT_GT(values.size(), 20u) << task << " " << to_string(q);
    }
  }
}

TEST(Renderer, FrameChangesWhenTheStateChanges) {
  Environment env("reacher_easy", 0);
  env.reset();
  Renderer r(env.model(), 84, 84, RenderQuality::kDmc);
  const auto a = render(env, r);
  const auto a_again = render(env, r);
  EXPECT_EQ(a, a_again) << "the same state must render the same frame";
  env.data()->qpos[0] += 1.0;
  mj_forward(env.model(), env.data());
  const auto b = render(env, r);
  EXPECT_GT(differing_pixels(a, b, 84 * 84), 20);
}

TEST(Renderer, SixtyFourPixelFramesWorkAndQualitiesDiffer) {
  Environment env("finger_turn_easy", 1);
  env.reset();
  Renderer dmc(env.model(), 64, 64, RenderQuality::kDmc);
  const auto a = render(env, dmc);
  Renderer fast(env.model(), 64, 64, RenderQuality::kFast);
  const auto b = render(env, fast);
  EXPECT_EQ(a.size(), 3u * 64 * 64);
  EXPECT_GT(differing_pixels(a, b, 64 * 64), 20) << "shadows/reflection should change the dmc frame";
}

TEST(Renderer, RejectsABadCameraOrSize) {
  Environment env("cartpole_swingup", 0);
  EXPECT_THROW(Renderer(env.model(), 84, 84, RenderQuality::kFast, 7), std::invalid_argument);
  EXPECT_THROW(Renderer(env.model(), 0, 84, RenderQuality::kFast), std::invalid_argument);
  EXPECT_THROW(parse_render_quality("ultra"), std::invalid_argument);
}

// Centroid (column, row) of the pixels that change when the pole is hidden.
std::pair<double, double> pole_centroid(double theta, int size) {
  Environment env("cartpole_swingup", 0);
  env.reset();
  mjModel* m = env.model();
  mjData* d = env.data();
  d->qpos[0] = 0, d->qpos[1] = theta;
  mj_forward(m, d);
  Renderer r(m, size, size, RenderQuality::kFast);
  const auto with_pole = render(env, r);
  const int pole = mj_name2id(m, mjOBJ_GEOM, "pole_1");
  const float saved[4] = {m->geom_rgba[4 * pole], m->geom_rgba[4 * pole + 1], m->geom_rgba[4 * pole + 2],
                          m->geom_rgba[4 * pole + 3]};
  m->geom_rgba[4 * pole + 3] = 0;  // an rgba that differs from the default wins over the material: invisible
  const auto without = render(env, r);
  for (int i = 0; i < 4; ++i) m->geom_rgba[4 * pole + i] = saved[i];
  const int plane = size * size;
  double sx = 0, sy = 0;
  int n = 0;
  for (int p = 0; p < plane; ++p) {
    int diff = 0;
    for (int c = 0; c < 3; ++c) diff += std::abs(int(with_pole[c * plane + p]) - int(without[c * plane + p]));
    if (diff > 24) sx += p % size, sy += p / size, ++n;
  }
  EXPECT_GT(n, 10) << "the pole is not visible at theta " << theta;
  return {sx / std::max(n, 1), sy / std::max(n, 1)};
}

TEST(Renderer, CartpolePoleShowsWhereTheStatePutsIt) {
  // Camera 0: at (0, −4, 1) looking along +y, image right = +x, image up = +z, fovy 45°.
  const int size = 84;
  const double f = (size / 2.0) / std::tan(22.5 * kPi / 180.0);
  auto project = [&](double x, double z) {  // pole midpoint at depth 4 → (column, row), top row first
    return std::pair<double, double>{size / 2.0 + f * x / 4.0 - 0.5, size / 2.0 - f * (z - 1.0) / 4.0 - 0.5};
  };
  // (θ = ±π/2 would lay the pole along the rails, which hide it.)
  for (double theta : {0.0, kPi / 4, -kPi / 4, 3 * kPi / 4, kPi}) {
    const auto [col, row] = pole_centroid(theta, size);
    const auto [ecol, erow] = project(0.5 * std::sin(theta), 1.0 + 0.5 * std::cos(theta));
    EXPECT_NEAR(col, ecol, 2.0) << "theta " << theta;
    EXPECT_NEAR(row, erow, 2.0) << "theta " << theta;
  }
}

}  // namespace
}  // namespace rcac
