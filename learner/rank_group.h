// rank_group.h — what the learner process of a run over several ranks (mpirun rcac-launch) needs from the other
// ranks besides its gradient mean: the per-iteration agreement (stop, everyone ready, the ranks table due), the
// start-up checks (same configuration and layouts, same resume point), the state-hash check and the ranks table's
// gather. Every call is a collective: every rank makes the same calls in the same order. The MPI implementation is
// learner/mpi_rank_group.h; this header never includes MPI, so the learner library does not link it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "ipc/control.h"
#include "learner/gradient_reducer.h"

namespace rcac::learner {

struct Agreement {
  bool stop = false;       // some rank was asked to stop
  bool all_ready = false;  // every rank may update now (its limiter allows it and its shard holds transitions)
  bool gather = false;     // rank 0 asks for the ranks table
};

class RankGroup {
 public:
  virtual ~RankGroup() = default;
  virtual int rank() const = 0;
  virtual int ranks() const = 0;
  virtual GradientReducer& reducer() = 0;
  virtual Agreement agree(bool stop, bool ready, bool gather) = 0;
  // "" when `lines` (key=value, one per line) are the same on every rank; else a message naming the first key and
  // the ranks that differ from rank 0.
  virtual std::string compare_lines(const std::string& lines, const std::string& what) = 0;
  // "" when `value` is the same on every rank, else a message naming the ranks whose value differs from rank 0's.
  virtual std::string compare_value(uint64_t value, const std::string& what) = 0;
  // Every rank's row, on every rank.
  virtual std::vector<ipc::RankRow> gather(const ipc::RankRow& mine) = 0;
};

}  // namespace rcac::learner
