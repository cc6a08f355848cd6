// run_command.h — runs a shell command line for the CLI tests and returns its exit status and captured output.
// Test helper only; never used by the tools themselves.
#pragma once

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <array>
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

namespace rcac::testing {

// Under AddressSanitizer the tools run several times slower (and the suite's tests share two cores): the bounds that
// tell a hang from a slow run scale by this.
#if defined(__SANITIZE_ADDRESS__)
constexpr int kSlow = 3;
#else
constexpr int kSlow = 1;
#endif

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

// Starts argv[0] with argv in the background, stdout and stderr into out_file; returns its pid. own_group: the
// child leads a new process group (kill(-pid, sig) then reaches it and all its children, as a terminal's Ctrl-C).
inline pid_t spawn_process(const std::vector<std::string>& argv, const std::string& out_file, bool own_group = false) {
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    if (own_group) setpgid(0, 0);
    const int fd = open(out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1), dup2(fd, 2);
    execv(args[0], args.data());
    _exit(127);
  }
  return pid;
}

// Waits for pid to exit; its exit status, 128 + signal when killed, or -1 after `seconds` (the process is then
// killed so no test leaves one behind).
inline int wait_exit(pid_t pid, double seconds) {
  const auto t0 = std::chrono::steady_clock::now();
  for (;;) {
    int st = 0;
    if (waitpid(pid, &st, WNOHANG) == pid) return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > seconds) {
      kill(pid, SIGKILL);
      waitpid(pid, &st, 0);
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

// Polls p() every 20 ms for up to `seconds`.
template <class Pred>
bool wait_until(Pred p, double seconds) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < seconds) {
    if (p()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return p();
}

}  // namespace rcac::testing
