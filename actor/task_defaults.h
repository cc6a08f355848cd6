// task_defaults.h — the per-task settings kept in configs/tasks/<task>.yaml (the action repeat of PlaNet's
// protocol, and room for more). Unknown keys or bad values are errors naming the file and the key.
#pragma once

#include <string>

namespace rcac {

struct TaskDefaults {
  std::string task;
  int action_repeat = 1;
};

// Reads <configs_dir>/tasks/<task>.yaml; throws std::runtime_error with the path if it is missing or wrong.
TaskDefaults load_task_defaults(const std::string& task, const std::string& configs_dir);
TaskDefaults load_task_defaults(const std::string& task);  // configs_dir() of project_paths.h

}  // namespace rcac
