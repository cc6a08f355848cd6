// segment_guard.h — a node's segments removed even when its launcher is SIGKILLed (mpirun ends an aborted job by
// killing every rank's process group one second after SIGTERM): a small process in a session of its own, out of
// reach of those group signals, that waits for the launcher's end on a pipe and then removes the run's segments
// whose creator is gone. Never touches a segment whose creator is alive.
#pragma once

#include <string>

namespace rcac::tools {

// Forks the guard of `run_id` (segments named exactly that). Call before creating the segments, while the
// process has no threads. Returns false if it could not start (the run goes on; a later launch reports stale
// segments as before).
bool start_segment_guard(const std::string& run_id);

}  // namespace rcac::tools
