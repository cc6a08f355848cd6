// child_process.h — starting and reaping the processes of a run (rcac-launch, rcac-bench system): fork + exec of a
// sibling binary with stdout/stderr appended to a file, the child asking the kernel for SIGTERM if its parent dies
// (so a SIGKILLed launcher still gets a final checkpoint from its learner). Never waits without a timeout.
#pragma once

#include <sys/types.h>

#include <string>
#include <vector>

namespace rcac::tools {

// The directory of the running executable (where rcac-learner and rcac-actor are built or installed beside it).
std::string own_bin_dir();

// Starts `argv[0]` (a path) with `argv`; output appended to out_file. Throws std::runtime_error if fork fails;
// an exec failure shows as exit status 127 of the child. `inherit`: descriptors (made close-on-exec, so no other
// child gets them) the child keeps open under the same numbers.
pid_t spawn(const std::vector<std::string>& argv, const std::string& out_file, const std::vector<int>& inherit = {});

struct Exit {
  pid_t pid = 0;
  int status = 0;  // exit status, or 128 + signal when killed
  bool signaled = false;
  int signal = 0;
};
// Reaps one exited child without blocking; pid 0 when none has exited.
Exit reap_any();
// Reaps `pid` if it has exited (true, *e filled), without blocking.
bool reap(pid_t pid, Exit* e);
// "exit status N" or "killed by signal SIGKILL"
std::string describe(const Exit& e);

}  // namespace rcac::tools
