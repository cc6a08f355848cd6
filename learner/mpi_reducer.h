// mpi_reducer.h — the data-parallel learner's collectives over MPI (Debian's OpenMPI): the gradient mean of every
// optimiser step as reduce-scatter + all-gather (each chunk's sum is computed once, by the rank that owns it, so
// every rank gets the same bits: an all-reduce over 3 or more ranks does not promise that; over 2 ranks it does,
// and moves fewer bytes, so 2 ranks use it — one all-reduce per span, in place), and the cross-rank state check.
// Knows nothing of networks: it averages the float spans it is handed; calls() counts one per average() (the
// spans of one call are one collective over 3 or more ranks, one all-reduce each over 2).
#pragma once

#include <mpi.h>

#include <cstdint>
#include <string>
#include <vector>

#include "learner/gradient_reducer.h"

namespace rcac::learner {

class MpiReducer final : public GradientReducer {
 public:
  explicit MpiReducer(MPI_Comm comm);
  void average(std::initializer_list<std::span<float>> grads) override;
  int rank() const override { return rank_; }
  int ranks() const override { return ranks_; }
  // Since the last reset_stats(): seconds inside the collectives, gradient bytes averaged, collectives.
  double seconds() const { return seconds_; }
  uint64_t bytes() const { return bytes_; }
  uint64_t calls() const { return calls_; }
  void reset_stats() { seconds_ = 0, bytes_ = 0, calls_ = 0; }

 private:
  MPI_Comm comm_;
  int rank_ = 0, ranks_ = 1;
  std::vector<float> send_, chunk_, all_;
  double seconds_ = 0;
  uint64_t bytes_ = 0, calls_ = 0;
};

// Every rank's value of `hash` (gathered on every rank); "" when they are all equal, else a message naming the
// ranks whose hash differs from rank 0's.
std::string compare_across_ranks(MPI_Comm comm, uint64_t hash, const std::string& what);

// MPI for the process's lifetime when it was started by mpirun/srun (OMPI_COMM_WORLD_SIZE, PMI_SIZE or
// PMIX_RANK in the environment); a plain start stays a single process and never calls MPI.
// MPI is asked for MPI_THREAD_FUNNELED (only the main thread calls MPI; OpenMP threads never do) and refused
// with a clear error where the library gives less. comm() is the process's own duplicate of MPI_COMM_WORLD, so no
// library sharing the world communicator can match rcac's collectives.
class MpiSession {
 public:
  MpiSession(int* argc, char*** argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  bool active() const { return active_; }
  int rank() const { return rank_; }
  int ranks() const { return ranks_; }
  MPI_Comm comm() const { return comm_; }
  // The process's exit status `rc`, ending the whole job first where this rank ends alone: over several ranks, a
  // non-zero exit the ranks did not agree on (`agreed`: every rank ends the same way at the same point) leaves
  // the others inside a collective forever, and MPI_Finalize would wait for them — so MPI_Abort ends every rank
  // (mpirun's exit status is then non-zero). `who` names the program in the message.
  int finish(int rc, bool agreed, const char* who);

 private:
  bool active_ = false;
  int rank_ = 0, ranks_ = 1;
  MPI_Comm comm_ = MPI_COMM_NULL;
};

bool started_by_mpi_launcher();

// Throws std::runtime_error naming `what` and MPI's message unless rc is MPI_SUCCESS.
void check_mpi(int rc, const char* what);

}  // namespace rcac::learner
