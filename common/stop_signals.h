// stop_signals.h — how every rcac process hears "stop": SIGINT and SIGTERM (and SIGHUP where asked) call a handler
// that only sets a flag the process's loop polls. Never does any work inside a signal handler.
#pragma once

#include <csignal>

namespace rcac {

inline void install_stop_signals(void (*handler)(int), bool hangup = false) {
  struct sigaction sa {};
  sa.sa_handler = handler;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  if (hangup) sigaction(SIGHUP, &sa, nullptr);
}

}  // namespace rcac
