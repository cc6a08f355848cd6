// environment.cpp — dm_control's control.Environment + Physics.step for the tasks of the registry.
// Must never clip actions (MuJoCo clamps ctrl internally) nor call mj_forward after stepping (touch sensors
// must lag one sub-step exactly as upstream).
#include "actor/environment.h"

#include <cmath>
#include <cstring>
#include <stdexcept>

#include "actor/tasks/registry.h"
#include "common/project_paths.h"

namespace rcac {

Environment::Environment(std::string_view task_name, uint32_t seed)
    : Environment(task_name, seed, models_dir()) {}

Environment::Environment(std::string_view task_name, uint32_t seed, const std::string& model_dir)
    : task_(make_task(task_name)), random_(seed) {
  model_ = load_model_xml(model_dir + "/" + task_->info().domain + ".xml");
  data_ = DataPtr(mj_makeData(model_.get()));
  if (!data_) throw MujocoError("mj_makeData failed for " + task_->info().name);
  task_->bind(model_.get());
  obs_.assign(task_->info().observation_names.size(), 0.0);

  // control.Environment: n_sub_steps = round(control_timestep / timestep), which must divide exactly.
  const double dt = model_->opt.timestep;
  const double control_dt = task_->info().control_timestep;
  if (control_dt > 0.0) {
    n_sub_steps_ = static_cast<int>(std::lround(control_dt / dt));
    if (std::abs(n_sub_steps_ * dt - control_dt) > 1e-8)
      throw std::invalid_argument("control timestep is not a multiple of the physics timestep for " +
                                  task_->info().name);
  }
  step_limit_ = task_->info().time_limit / (dt * n_sub_steps_);
}

TimeStep Environment::reset() {
  mjModel* m = model_.get();
  mjData* d = data_.get();
  // Physics.reset_context(): reset, forward without actuation, initialize_episode, forward without actuation.
  episode_random_ = random_.state();
  mj_resetData(m, d);
  forward_without_actuation(m, d);
  task_->initialize_episode(m, d, random_);
  forward_without_actuation(m, d);
  step_count_ = 0;
  needs_reset_ = false;
  refresh_observation();
  return TimeStep{0.0, 1.0, true, false};
}

TimeStep Environment::step(std::span<const double> action) {
  if (needs_reset_) throw std::logic_error("Environment::step called before reset() or after the episode's last step");
  if (static_cast<int>(action.size()) != model_->nu)
    throw std::invalid_argument(task_->info().name + " takes actions of size " + std::to_string(model_->nu) +
                                ", got " + std::to_string(action.size()));
  for (size_t i = 0; i < action.size(); ++i)
    if (!std::isfinite(action[i]))
      throw std::invalid_argument("action element " + std::to_string(i) + " is not finite");

  mjModel* m = model_.get();
  mjData* d = data_.get();
  for (int i = 0; i < m->nu; ++i) d->ctrl[i] = action[i];
  for (int i = 0; i < n_sub_steps_; ++i) mj_step(m, d);
  mj_step1(m, d);

  TimeStep ts;
  ts.reward = task_->reward(m, d);  // reward first, then observation, both from the post-step state
  refresh_observation();
  ++step_count_;
  ts.last = step_count_ >= step_limit_;
  needs_reset_ = ts.last;
  return ts;
}

namespace {
// Snapshot layout: this header, then the data's state arrays of state_arrays() in order. The model's per-episode
// edits are not stored (the model holds megabytes of textures): restore() redoes the episode's reset from the
// random state it started with, which makes the same edits.
struct SnapshotHeader {
  char magic[8] = {'R', 'C', 'A', 'C', 'E', 'N', 'V', '1'};
  char task[32] = {};  // the task's name, NUL-padded (reacher_easy and reacher_hard share a model)
  int32_t mujoco_version = 0;
  int32_t state_doubles = 0;
  int32_t step_count = 0;
  int32_t needs_reset = 0;
  double time = 0;
  NumpyRandomState::State episode_random;  // the random state the episode's reset started from
};
static_assert(sizeof(SnapshotHeader) == 8 + 32 + 4 * 4 + 8 + sizeof(NumpyRandomState::State),
              "SnapshotHeader must have no implicit padding");

struct StateArray {
  mjtNum* p;
  int n;
};
// What the next steps depend on beyond qpos and qvel — the solver's warm start, the controls, the applied forces,
// mocap and user data — and the sensor values, whose acceleration-stage ones (touch) lag one sub-step and cannot
// be recomputed. Everything else of mjData is derived: mj_step1 rebuilds it from these.
std::vector<StateArray> state_arrays(const mjModel* m, mjData* d) {
  return {{d->qpos, m->nq},           {d->qvel, m->nv},          {d->act, m->na},
          {d->qacc_warmstart, m->nv}, {d->ctrl, m->nu},          {d->qfrc_applied, m->nv},
          {d->xfrc_applied, 6 * m->nbody}, {d->mocap_pos, 3 * m->nmocap}, {d->mocap_quat, 4 * m->nmocap},
          {d->userdata, m->nuserdata}, {d->sensordata, m->nsensordata}};
}
int state_doubles(const std::vector<StateArray>& arrays) {
  int n = 0;
  for (const auto& a : arrays) n += a.n;
  return n;
}
}  // namespace

std::string Environment::snapshot() const {
  const mjModel* m = model_.get();
  const auto arrays = state_arrays(m, data_.get());
  SnapshotHeader h;
  task_->info().name.copy(h.task, sizeof h.task - 1);
  h.mujoco_version = mj_version();
  h.state_doubles = state_doubles(arrays);
  h.step_count = step_count_, h.needs_reset = needs_reset_ ? 1 : 0;
  h.time = data_->time;
  h.episode_random = episode_random_;
  std::string out(sizeof h + sizeof(mjtNum) * h.state_doubles, '\0');
  char* w = out.data();
  std::memcpy(w, &h, sizeof h), w += sizeof h;
  for (const auto& a : arrays)  // an empty array (no mocap bodies, no userdata) may have no pointer
    if (a.n > 0) std::memcpy(w, a.p, sizeof(mjtNum) * a.n), w += sizeof(mjtNum) * a.n;
  return out;
}

void Environment::restore(std::string_view bytes) {
  mjModel* m = model_.get();
  mjData* d = data_.get();
  const auto arrays = state_arrays(m, d);
  SnapshotHeader h;
  const SnapshotHeader expect;
  const std::string what = "a simulation snapshot for " + task_->info().name;
  if (bytes.size() < sizeof h) throw std::invalid_argument(what + " is truncated");
  std::memcpy(&h, bytes.data(), sizeof h);
  if (std::memcmp(h.magic, expect.magic, sizeof h.magic) != 0) throw std::invalid_argument(what + " is not one");
  const std::string task(h.task, strnlen(h.task, sizeof h.task));
  if (task != task_->info().name) throw std::invalid_argument(what + " was made on " + task);
  if (h.mujoco_version != mj_version())
    throw std::invalid_argument(what + " was made by MuJoCo " + std::to_string(h.mujoco_version) + ", this is " +
                                std::to_string(mj_version()));
  if (h.state_doubles != state_doubles(arrays) || bytes.size() != sizeof h + sizeof(mjtNum) * h.state_doubles)
    throw std::invalid_argument(what + " holds another model (made from another model file)");
  // The episode's reset again, from its own random state: the model's edits, and the random state after it.
  random_.set_state(h.episode_random);
  reset();
  const char* r = bytes.data() + sizeof h;
  for (const auto& a : arrays)
    if (a.n > 0) std::memcpy(a.p, r, sizeof(mjtNum) * a.n), r += sizeof(mjtNum) * a.n;
  d->time = h.time;
  // The step left mjData as mj_step1 made it (positions, velocities and their sensors); the acceleration-stage
  // sensors just restored are not touched by it.
  mj_step1(m, d);
  step_count_ = h.step_count;
  needs_reset_ = h.needs_reset != 0;
  refresh_observation();
}

void Environment::refresh_observation() { task_->observation(model_.get(), data_.get(), obs_.data()); }

}  // namespace rcac
