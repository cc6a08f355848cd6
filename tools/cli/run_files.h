// run_files.h — small file helpers of the run directory shared by rcac-train and rcac-launch: atomic text writes
// (config.yaml). Never deletes anything.
#pragma once

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

namespace rcac::tools {

inline void write_text(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream o(tmp, std::ios::trunc);
    o << text;
    if (!o) throw std::runtime_error("cannot write " + tmp);
  }
  std::filesystem::rename(tmp, path);
}

}  // namespace rcac::tools
