// project_paths.cpp — resolves the project's data directories. Must not cache: tests set RCAC_HOME.
#include "common/project_paths.h"

#include <cstdlib>

namespace rcac {

std::string project_home() {
  const char* env = std::getenv("RCAC_HOME");
  return (env && *env) ? std::string(env) : std::string(RCAC_HOME_DEFAULT);
}
std::string models_dir() { return project_home() + "/actor/models"; }
std::string configs_dir() { return project_home() + "/configs"; }

}  // namespace rcac
