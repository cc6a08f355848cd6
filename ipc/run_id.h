// run_id.h — the name a run directory's shared-memory segments carry: what rcac-launch creates them under and what
// rcac-inspect finds a run folder by. Pure naming: never touches a segment or the directory.
#pragma once

#include <string>

namespace rcac::ipc {

// The run's segment name for a run directory: its base name (letters, digits, '-', '_'; ≤ 24) + '-' + 8 hex digits
// of the absolute path, so one directory always maps to one run id and two directories never share one. A run
// over several ranks: rank k's segments are named run_id_for(run_dir) + "-r<k>".
std::string run_id_for(const std::string& run_dir);
std::string node_run_id(const std::string& run_dir, int rank, int ranks);

}  // namespace rcac::ipc
