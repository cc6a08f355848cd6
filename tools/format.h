// format.h — console formatting shared by the tools' progress lines (durations, counts). Display only: nothing
// here may feed a computation.
#pragma once

#include <cstdio>
#include <string>

namespace rcac::tools {

inline std::string fmt_duration(double s) {
  if (!(s >= 0) || s > 1e8) return "?";
  const long t = static_cast<long>(s);
  char b[32];
  std::snprintf(b, sizeof b, "%ldh%02ldm%02lds", t / 3600, t / 60 % 60, t % 60);
  return b;
}

}  // namespace rcac::tools
