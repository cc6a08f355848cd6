// registry.h — the seven supported task names and the factory that builds one by name.
// Unknown names throw UnknownTask whose message lists the valid ones; never returns null.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "actor/tasks/task.h"

namespace rcac {

struct UnknownTask : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

const std::vector<std::string>& task_names();
std::unique_ptr<Task> make_task(std::string_view name);

}  // namespace rcac
