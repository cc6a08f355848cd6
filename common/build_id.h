// build_id.h — which build this process is: a hash of its own executable's bytes (/proc/self/exe), so that the
// ranks of one run can check that they run the same binary (a node with an older copy, or one built for another
// CPU, computes other bits). Read once per process. Never used for anything but comparing builds.
#pragma once

#include <string>

namespace rcac {

// 16 hex digits of FNV-1a over the executable file; "unknown" where it cannot be read.
const std::string& build_id();

}  // namespace rcac
