// task_defaults.cpp — yaml-cpp reader for configs/tasks/*.yaml. Must reject what it does not understand
// rather than ignore it (a typo must never silently fall back to a default).
#include "actor/task_defaults.h"

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <stdexcept>

#include "common/project_paths.h"

namespace rcac {

TaskDefaults load_task_defaults(const std::string& task) { return load_task_defaults(task, configs_dir()); }

TaskDefaults load_task_defaults(const std::string& task, const std::string& configs_dir) {
  const std::string path = configs_dir + "/tasks/" + task + ".yaml";
  if (!std::filesystem::exists(path)) throw std::runtime_error("no task config " + path);
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
  if (!root.IsMap()) throw std::runtime_error(path + ": expected a mapping of keys to values");
  TaskDefaults out;
  out.task = task;
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    try {
      if (key == "task") {
        if (kv.second.as<std::string>() != task)
          throw std::runtime_error("names task '" + kv.second.as<std::string>() + "'");
      } else if (key == "action_repeat") {
        out.action_repeat = kv.second.as<int>();
        if (out.action_repeat < 1 || out.action_repeat > 1000) throw std::runtime_error("must be in 1..1000");
      } else {
        throw std::runtime_error("unknown key (valid: task, action_repeat)");
      }
    } catch (const YAML::Exception& e) {
      throw std::runtime_error(path + ": key '" + key + "': wrong type (" + e.what() + ")");
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(path + ": key '" + key + "': " + e.what());
    }
  }
  return out;
}

}  // namespace rcac
