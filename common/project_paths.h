// project_paths.h — where a binary finds the project's data files (actor/models, configs).
// RCAC_HOME (environment) overrides the source tree compiled in; never guesses from the working directory.
#pragma once

#include <string>

namespace rcac {

std::string project_home();   // RCAC_HOME if set, else the source directory the build came from
std::string models_dir();     // <home>/actor/models
std::string configs_dir();    // <home>/configs

}  // namespace rcac
