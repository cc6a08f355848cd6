// project_paths.cpp — resolves the project's data directories. Must not cache: tests set RCAC_HOME.
#include "common/project_paths.h"

#include <cstdlib>
#include <filesystem>
#include <system_error>

namespace rcac {

std::string project_home() {
  const char* env = std::getenv("RCAC_HOME");
  if (env && *env) return env;
  // An installed binary (cmake --install): <prefix>/bin/rcac-* with its data in <prefix>/share/rcac.
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const std::filesystem::path share = exe.parent_path().parent_path() / "share" / "rcac";
    if (std::filesystem::exists(share / "configs" / "defaults.yaml", ec)) return share.string();
  }
  return RCAC_HOME_DEFAULT;
}
std::string models_dir() { return project_home() + "/actor/models"; }
std::string configs_dir() { return project_home() + "/configs"; }

}  // namespace rcac
