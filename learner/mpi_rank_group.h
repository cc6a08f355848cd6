// mpi_rank_group.h — RankGroup over MPI_COMM_WORLD (learner/rank_group.h): small all-reduces for the agreement,
// broadcasts for the start-up comparisons, a gather for the ranks table, MpiReducer for the gradients. Never
// calls MPI outside the methods it is asked for (each a collective).
#pragma once

#include <mpi.h>

#include "learner/mpi_reducer.h"
#include "learner/rank_group.h"

namespace rcac::learner {

class MpiRankGroup final : public RankGroup {
 public:
  explicit MpiRankGroup(MPI_Comm comm);
  int rank() const override { return reducer_.rank(); }
  int ranks() const override { return reducer_.ranks(); }
  GradientReducer& reducer() override { return reducer_; }
  Agreement agree(bool stop, bool ready, bool gather) override;
  std::string compare_lines(const std::string& lines, const std::string& what) override;
  std::string compare_value(uint64_t value, const std::string& what) override;
  std::vector<ipc::RankRow> gather(const ipc::RankRow& mine) override;

 private:
  MPI_Comm comm_;
  MpiReducer reducer_;
};

}  // namespace rcac::learner
