// probe_set.cpp — the probe draws: an episode start of the task (its model-side randomisation: targets, sizes),
// then the coverage coordinates set to uniform draws of reachable states free of penetrating contacts, velocities
// zero, positions propagated (mj_forward), rendered. Never steps physics.
#include "actor/probe_set.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>

#include "actor/environment.h"
#include "actor/evaluate.h"
#include "actor/renderer.h"
#include "common/coverage.h"
#include "common/numpy_random.h"

namespace rcac {

uint32_t probe_seed(std::string_view task) {
  uint32_t h = 2166136261u;  // FNV-1a
  for (char ch : task) h = (h ^ static_cast<uint8_t>(ch)) * 16777619u;
  return h;
}

double deepest_penetration(const mjModel* m, const mjData* d) {
  (void)m;
  double deepest = 0;
  for (int i = 0; i < d->ncon; ++i) deepest = std::max(deepest, -d->contact[i].dist - d->contact[i].includemargin);
  return deepest;
}

namespace {
// The probe states in order: for state i, an episode start (the model-side randomisation), then coverage
// coordinates drawn uniformly until they are reachable (coverage_reachable) and, set with velocities zero and
// propagated (mj_forward), no contact penetrates deeper than its margin; then each(i, coordinates) with env in it.
template <class Each>
void for_each_probe_state(Environment& env, const CoverageSpec& spec, int n, Each&& each) {
  NumpyRandomState draws(probe_seed(spec.task) ^ 0x9B0BEu);
  mjModel* m = env.model();
  mjData* d = env.data();
  if (m->nq != spec.qpos_size)
    throw std::logic_error(spec.task + ": the model has " + std::to_string(m->nq) + " positions, the coverage spec " +
                           std::to_string(spec.qpos_size));
  std::vector<double> v(spec.axes.size());
  for (int i = 0; i < n; ++i) {
    env.reset();
    for (int attempt = 0;; ++attempt) {  // a unit disc in its square: 79 % of draws land inside
      if (attempt == 1000) throw std::logic_error(spec.task + ": no reachable probe state in 1000 draws");
      for (size_t k = 0; k < spec.axes.size(); ++k) v[k] = draws.uniform(spec.axes[k].lo, spec.axes[k].hi);
      if (!coverage_reachable(spec, v.data())) continue;
      for (size_t k = 0; k < spec.axes.size(); ++k) {
        const CoverageAxis& a = spec.axes[k];
        d->qpos[a.qpos] = v[k] - a.offset + (a.minus >= 0 ? d->qpos[a.minus] : 0.0);
      }
      for (int k = 0; k < m->nv; ++k) d->qvel[k] = 0;
      mj_forward(m, d);
      if (deepest_penetration(m, d) <= 0) break;  // a ball inside the cup's wall, a finger inside the spinner: again
    }
    each(i, v);
  }
}
}  // namespace

std::vector<std::vector<double>> probe_coordinates(std::string_view task, int n) {
  const CoverageSpec& spec = coverage_spec(task);
  Environment env(spec.task, probe_seed(task));
  std::vector<std::vector<double>> out;
  for_each_probe_state(env, spec, n, [&](int, const std::vector<double>& v) { out.push_back(v); });
  return out;
}

std::vector<uint8_t> make_probe_set(const TrainConfig& c, int n) {
  if (!c.pixels()) throw std::invalid_argument("a probe set is made of pixel observations; mode " + c.mode + " has none");
  const PixelEnvOptions o = env_options(c);
  const CoverageSpec& spec = coverage_spec(c.task);
  Environment env(c.task, probe_seed(c.task));
  Renderer renderer(env.model(), o.size, o.size, o.quality, o.camera_id);
  const size_t fb = 3ull * o.size * o.size, P = fb * static_cast<size_t>(o.frame_stack);
  std::vector<uint8_t> out(P * static_cast<size_t>(n));
  for_each_probe_state(env, spec, n, [&](int i, const std::vector<double>&) {
    uint8_t* obs = out.data() + P * static_cast<size_t>(i);
    renderer.render(env.model(), env.data(), obs + P - fb);
    for (int k = 0; k + 1 < o.frame_stack; ++k) std::memcpy(obs + fb * k, obs + P - fb, fb);
  });
  return out;
}

}  // namespace rcac
