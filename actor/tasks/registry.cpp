// registry.cpp — maps task names to task objects with their per-task constants (target sizes from
// reacher.py _SMALL_TARGET/_BIG_TARGET and finger.py _EASY/_HARD_TARGET_SIZE).
#include "actor/tasks/registry.h"

#include "actor/tasks/domains.h"

namespace rcac {

const std::vector<std::string>& task_names() {
  static const std::vector<std::string> names = {"cartpole_swingup", "reacher_easy",     "reacher_hard",
                                                 "ball_in_cup_catch", "finger_spin",     "finger_turn_easy",
                                                 "finger_turn_hard"};
  return names;
}

std::unique_ptr<Task> make_task(std::string_view name) {
  if (name == "cartpole_swingup") return make_cartpole_swingup();
  if (name == "reacher_easy") return make_reacher("reacher_easy", 0.05);
  if (name == "reacher_hard") return make_reacher("reacher_hard", 0.015);
  if (name == "ball_in_cup_catch") return make_ball_in_cup_catch();
  if (name == "finger_spin") return make_finger_spin();
  if (name == "finger_turn_easy") return make_finger_turn("finger_turn_easy", 0.07);
  if (name == "finger_turn_hard") return make_finger_turn("finger_turn_hard", 0.03);
  std::string list;
  for (const auto& n : task_names()) list += (list.empty() ? "" : ", ") + n;
  throw UnknownTask("unknown task '" + std::string(name) + "'; valid tasks: " + list);
}

}  // namespace rcac
