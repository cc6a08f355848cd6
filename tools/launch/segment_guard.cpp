// segment_guard.cpp — the guard process: setsid, stdio to /dev/null, wait for EOF on the launcher's pipe and for
// the launcher to be gone, remove.
#include "tools/launch/segment_guard.h"

#include <fcntl.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>

#include "ipc/segment.h"

namespace rcac::tools {

bool start_segment_guard(const std::string& run_id) {
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) return false;  // the launcher's children never hold the write end
  const pid_t pid = fork();
  if (pid < 0) {
    close(fds[0]), close(fds[1]);
    return false;
  }
  if (pid > 0) {
    close(fds[0]);  // the write end stays open in the launcher until it ends, however it ends
    return true;
  }
  // The guard. The launcher is its parent (until it ends).
  const pid_t launcher = getppid();
  const uint64_t launcher_ticks = ipc::process_start_ticks(launcher);
  // Its own session: mpirun's signals to the rank's process group do not reach it.
  setsid();
  for (int s : {SIGINT, SIGTERM, SIGHUP, SIGUSR1, SIGUSR2, SIGPIPE}) std::signal(s, SIG_IGN);
  const int null = open("/dev/null", O_RDWR);
  for (int fd = 0; fd <= 2; ++fd) dup2(null, fd);  // holds none of mpirun's output pipes
  rlimit lim{};
  const int max_fd = getrlimit(RLIMIT_NOFILE, &lim) == 0 ? static_cast<int>(std::min<rlim_t>(lim.rlim_cur, 65536)) : 1024;
  for (int fd = 3; fd < max_fd; ++fd)
    if (fd != fds[0]) close(fd);
  // EOF: the launcher is gone (a clean end has already removed everything; then this finds nothing).
  for (char b;;) {
    const ssize_t n = read(fds[0], &b, 1);
    if (n == 0 || (n < 0 && errno != EINTR)) break;
  }
  // The pipe closes while the launcher is still exiting: wait (≤ 30 s) until the kernel says it is gone (or a
  // zombie), so that its segments count as stale.
  for (int i = 0; i < 600 && ipc::process_alive(launcher, launcher_ticks); ++i) usleep(50 * 1000);
  try {
    ipc::remove_stale_segments(run_id, true);
  } catch (...) {
  }
  _exit(0);
}

}  // namespace rcac::tools
