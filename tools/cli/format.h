// format.h — console formatting shared by the tools' progress lines (durations, counts, commands to copy). Display
// only: nothing here may feed a computation.
#pragma once

#include <cctype>
#include <cstdint>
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

// 1234567 → "1,234,567". Built digit by digit: std::string::insert here trips GCC 12's -Wrestrict false positive.
inline std::string with_commas(uint64_t v) {
  const std::string d = std::to_string(v);
  std::string s;
  for (size_t i = 0; i < d.size(); ++i) {
    if (i > 0 && (d.size() - i) % 3 == 0) s += ',';
    s += d[i];
  }
  return s;
}

// A path as a shell word a user can paste: as it is where it holds only safe characters, else in single quotes
// ('it'\''s' for a quote inside).
inline std::string shell_quoted(const std::string& s) {
  bool plain = !s.empty();
  for (unsigned char ch : s)
    if (!(std::isalnum(ch) || ch == '/' || ch == '.' || ch == '-' || ch == '_' || ch == '+' || ch == ':' || ch == '@'))
      plain = false;
  if (plain) return s;
  std::string q = "'";
  for (char ch : s) q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return q + "'";
}

}  // namespace rcac::tools
