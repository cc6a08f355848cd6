// child_process.cpp — fork/exec/waitpid for the run's processes.
#include "tools/launch/child_process.h"

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "common/stop_signals.h"

namespace rcac::tools {

std::string own_bin_dir() {
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot read /proc/self/exe: " + ec.message());
  return exe.parent_path().string();
}

pid_t spawn(const std::vector<std::string>& argv, const std::string& out_file, const std::vector<int>& inherit) {
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const pid_t parent = ::getpid();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) _exit(125);  // the parent died before prctl took effect
    const int fd = ::open(out_file.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
    }
    for (const int keep : inherit) ::fcntl(keep, F_SETFD, 0);  // this child's own descriptor table
    reset_stop_signals();
    execv(args[0], args.data());
    _exit(127);
  }
  return pid;
}

namespace {
Exit decoded(pid_t pid, int st) {
  Exit e;
  e.pid = pid;
  if (WIFSIGNALED(st)) {
    e.signaled = true, e.signal = WTERMSIG(st), e.status = 128 + e.signal;
  } else {
    e.status = WEXITSTATUS(st);
  }
  return e;
}
}  // namespace

Exit reap_any() {
  int st = 0;
  const pid_t pid = waitpid(-1, &st, WNOHANG);
  return pid > 0 ? decoded(pid, st) : Exit{};
}

bool reap(pid_t pid, Exit* e) {
  int st = 0;
  if (pid <= 0 || waitpid(pid, &st, WNOHANG) != pid) return false;
  *e = decoded(pid, st);
  return true;
}

std::string describe(const Exit& e) {
  if (e.signaled) return std::string("killed by signal ") + (sigabbrev_np(e.signal) ? "SIG" : "") +
                         (sigabbrev_np(e.signal) ? sigabbrev_np(e.signal) : std::to_string(e.signal));
  return "exit status " + std::to_string(e.status);
}

}  // namespace rcac::tools
