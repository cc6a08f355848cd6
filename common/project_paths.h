// project_paths.h — where a binary finds the project's data files (actor/models, configs).
// RCAC_HOME (environment) first; then an installed prefix's share/rcac beside the executable (cmake --install puts
// the data there); then the source tree compiled in. Never guesses from the working directory.
#pragma once

#include <string>

namespace rcac {

std::string project_home();   // RCAC_HOME if set, else <exe>/../share/rcac if installed, else the source directory
std::string models_dir();     // <home>/actor/models
std::string configs_dir();    // <home>/configs

}  // namespace rcac
