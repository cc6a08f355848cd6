// environment.h — one DMC task on real MuJoCo physics: reset/step with reward, discount and the flat state
// observation, stepping exactly as dm_control (dmc-tasks.md §1.1–1.2). Pipeline: ctrl ← action; mj_step × n; mj_step1.
// Owns its model (tasks edit model fields per episode), so never share one Environment's model with another.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "actor/mujoco_runtime.h"
#include "actor/tasks/task.h"
#include "common/numpy_random.h"

namespace rcac {

struct TimeStep {
  double reward = 0.0;    // 0 after reset (dm_control's None)
  double discount = 1.0;  // always 1 for these tasks (no early termination)
  bool first = false;
  bool last = false;
};

class Environment {
 public:
  // Loads <model_dir>/<domain>.xml; seed plays the role of dm_control's task_kwargs={'random': seed}.
  Environment(std::string_view task_name, uint32_t seed, const std::string& model_dir);
  explicit Environment(std::string_view task_name, uint32_t seed);  // model_dir = models_dir()

  TimeStep reset();
  // action: action_size() finite values; throws std::invalid_argument otherwise, or std::logic_error
  // when called after the last step of an episode without reset().
  TimeStep step(std::span<const double> action);

  std::span<const double> observation() const { return obs_; }
  const TaskInfo& info() const { return task_->info(); }
  const Task& task() const { return *task_; }
  int action_size() const { return model_->nu; }
  int observation_size() const { return static_cast<int>(obs_.size()); }
  int n_sub_steps() const { return n_sub_steps_; }
  int episode_steps() const { return static_cast<int>(step_limit_); }
  int step_count() const { return step_count_; }
  bool episode_over() const { return needs_reset_; }

  // The simulation's state mid-episode as bytes: the data's state arrays (qpos, qvel, act, the solver's warm start,
  // controls, applied forces, sensors), time, the episode's step count and the random state its reset began from.
  // restore() continues the episode bit-identically, in this object or in another one of the same task: it redoes
  // that reset (the task's edits of the model, and random() as it was after the reset), then overwrites the state.
  // Throws std::invalid_argument on a snapshot of another task or MuJoCo build, leaving this object as it was.
  std::string snapshot() const;
  void restore(std::string_view bytes);

  mjModel* model() { return model_.get(); }
  mjData* data() { return data_.get(); }
  const mjModel* model() const { return model_.get(); }
  const mjData* data() const { return data_.get(); }
  NumpyRandomState& random() { return random_; }

 private:
  void refresh_observation();
  std::unique_ptr<Task> task_;
  ModelPtr model_;
  DataPtr data_;
  NumpyRandomState random_;
  NumpyRandomState::State episode_random_{};  // random_ as the last reset() began
  std::vector<double> obs_;
  int n_sub_steps_ = 1;
  double step_limit_ = 0.0;
  int step_count_ = 0;
  bool needs_reset_ = true;
};

}  // namespace rcac
