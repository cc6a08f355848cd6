// run_id.cpp — a run directory's segment name (FNV-1a of its absolute, normalised path).
#include "ipc/run_id.h"

#include <cctype>
#include <cstdint>
#include <cstdio>
#include <filesystem>

namespace rcac::ipc {

namespace {
uint64_t fnv1a(const std::string& s) {
  uint64_t h = 0xCBF29CE484222325ull;
  for (unsigned char ch : s) h = (h ^ ch) * 0x100000001B3ull;
  return h;
}
}  // namespace

std::string run_id_for(const std::string& run_dir) {
  namespace fs = std::filesystem;
  const fs::path abs = fs::weakly_canonical(fs::absolute(run_dir));
  std::string base;
  for (char ch : abs.filename().string())
    if (std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_') base += ch;
  if (base.size() > 24) base.resize(24);
  if (base.empty()) base = "run";
  char hex[16];
  std::snprintf(hex, sizeof hex, "%08x", static_cast<uint32_t>(fnv1a(abs.string())));
  return base + "-" + hex;
}

std::string node_run_id(const std::string& run_dir, int rank, int ranks) {
  return ranks > 1 ? run_id_for(run_dir) + "-r" + std::to_string(rank) : run_id_for(run_dir);
}

}  // namespace rcac::ipc
