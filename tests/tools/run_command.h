// run_command.h — runs a shell command line for the CLI tests and returns its exit status and captured output.
// Test helper only; never used by the tools themselves.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace rcac::testing {

struct CommandResult {
  int status;       // the exit status, or -1 if the command did not exit normally
  std::string out;  // what it wrote to stdout (add "2>&1" to the command for stderr too)
};

inline CommandResult run_command(const std::string& cmd) {
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) out.append(buf.data(), n);
  const int st = pclose(p);
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

}  // namespace rcac::testing
