// stop_signals.h — how every long-running rcac process hears "stop" and outlives its terminal: SIGINT, SIGTERM,
// SIGHUP (a closed terminal, a dropped ssh connection) and SIGUSR1 (what mpirun forwards to every rank: the clean
// stop of a run over MPI) call a handler that only sets a flag the process's loop
// polls; SIGPIPE is ignored, so a closed stdout/stderr pipe (`… | tee log` with tee gone) makes console writes fail
// instead of killing the process, and the log file keeps everything. Never does any work inside a signal handler.
#pragma once

#include <fcntl.h>
#include <unistd.h>

#include <csignal>

namespace rcac {

// Standard descriptors that were closed before the process started are pointed at /dev/null, so a file the process
// opens later (a CSV, a checkpoint) can never receive console output meant for fd 1 or 2.
inline void guard_standard_fds() {
  for (int fd = 0; fd <= 2; ++fd)
    if (fcntl(fd, F_GETFD) == -1) {
      const int n = ::open("/dev/null", fd == 0 ? O_RDONLY : O_WRONLY);
      if (n >= 0 && n != fd) {
        dup2(n, fd);
        ::close(n);
      }
    }
}

inline void install_stop_signals(void (*handler)(int)) {
  guard_standard_fds();
  struct sigaction sa {};
  sa.sa_handler = handler;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGHUP, &sa, nullptr);
  sigaction(SIGUSR1, &sa, nullptr);
  struct sigaction ignore {};
  ignore.sa_handler = SIG_IGN;
  sigemptyset(&ignore.sa_mask);
  sigaction(SIGPIPE, &ignore, nullptr);
}

// For a child between fork and exec: the default dispositions back (an ignored SIGPIPE would otherwise be inherited
// by programs that rely on it, such as ffmpeg in a pipeline).
inline void reset_stop_signals() {
  for (int s : {SIGINT, SIGTERM, SIGHUP, SIGPIPE}) signal(s, SIG_DFL);
}

}  // namespace rcac
