// environment.cpp — dm_control's control.Environment + Physics.step for the tasks of the registry.
// Must never clip actions (MuJoCo clamps ctrl internally) nor call mj_forward after stepping (touch sensors
// must lag one sub-step exactly as upstream).
#include "actor/environment.h"

#include <cmath>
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

void Environment::refresh_observation() { task_->observation(model_.get(), data_.get(), obs_.data()); }

}  // namespace rcac
