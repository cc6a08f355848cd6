// domains.h — constructors of the task classes, one per DMC domain file. Internal to actor/tasks:
// other code gets tasks from the registry (registry.h), never from here.
#pragma once

#include <memory>
#include <string>

#include "actor/tasks/task.h"

namespace rcac {

std::unique_ptr<Task> make_reacher(const std::string& name, double target_size);
std::unique_ptr<Task> make_cartpole_swingup();
std::unique_ptr<Task> make_ball_in_cup_catch();
std::unique_ptr<Task> make_finger_spin();
std::unique_ptr<Task> make_finger_turn(const std::string& name, double target_radius);

}  // namespace rcac
