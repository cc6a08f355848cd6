// mpi_reducer.cpp — MpiReducer's packing and collectives, the hash comparison, MPI's start and end.
#include "learner/mpi_reducer.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace rcac::learner {

void check_mpi(int rc, const char* what) {
  if (rc != MPI_SUCCESS) {
    char msg[MPI_MAX_ERROR_STRING];
    int len = 0;
    MPI_Error_string(rc, msg, &len);
    throw std::runtime_error(std::string(what) + ": " + std::string(msg, static_cast<size_t>(len)));
  }
}

namespace {
void check(int rc, const char* what) { check_mpi(rc, what); }
}  // namespace

MpiReducer::MpiReducer(MPI_Comm comm) : comm_(comm) {
  check(MPI_Comm_rank(comm_, &rank_), "MPI_Comm_rank");
  check(MPI_Comm_size(comm_, &ranks_), "MPI_Comm_size");
}

void MpiReducer::average(std::initializer_list<std::span<float>> grads) {
  size_t n = 0;
  for (const auto& g : grads) n += g.size();
  if (ranks_ == 1 || n == 0) return;
  if (ranks_ == 2) {
    // Two ranks: each element's sum is one IEEE addition of the two contributions, which is commutative, so
    // whichever rank adds it gets the same bits. Every block is reduced where it lies, one blocking all-reduce
    // each: packing the blocks into one message would copy every byte twice (not measured against a message's
    // latency), and OpenMPI 4.1 runs an in-place non-blocking all-reduce as a binomial tree (a review timed it slower).
    bool poisoned = take_poison();
    const double t0 = MPI_Wtime();
    for (const auto& g : grads) {
      if (g.empty()) continue;
      if (poisoned) g[0] = std::numeric_limits<float>::quiet_NaN(), poisoned = false;  // a local check failed
      check(MPI_Allreduce(MPI_IN_PLACE, g.data(), static_cast<int>(g.size()), MPI_FLOAT, MPI_SUM, comm_),
            "MPI_Allreduce");
      for (float& v : g) v *= 0.5f;  // exact
    }
    seconds_ += MPI_Wtime() - t0;
    bytes_ += n * sizeof(float);
    ++calls_;
    return;
  }
  const size_t chunk = (n + ranks_ - 1) / ranks_, padded = chunk * ranks_;
  if (send_.size() < padded) send_.resize(padded);  // grows to the largest step's size once, then reused
  size_t at = 0;
  for (const auto& g : grads)
    if (!g.empty()) std::memcpy(send_.data() + at, g.data(), g.size() * sizeof(float)), at += g.size();
  std::memset(send_.data() + n, 0, (padded - n) * sizeof(float));
  if (take_poison()) send_[0] = std::numeric_limits<float>::quiet_NaN();  // a local check failed (finite_guard.h)
  const double t0 = MPI_Wtime();
  const float inv = 1.0f / static_cast<float>(ranks_);
  if (all_.size() < padded) all_.resize(padded);
  if (chunk_.size() < chunk) chunk_.resize(chunk);
  check(MPI_Reduce_scatter_block(send_.data(), chunk_.data(), static_cast<int>(chunk), MPI_FLOAT, MPI_SUM, comm_),
        "MPI_Reduce_scatter_block");
  for (size_t i = 0; i < chunk; ++i) chunk_[i] *= inv;
  check(MPI_Allgather(chunk_.data(), static_cast<int>(chunk), MPI_FLOAT, all_.data(), static_cast<int>(chunk),
                      MPI_FLOAT, comm_),
        "MPI_Allgather");
  seconds_ += MPI_Wtime() - t0;
  bytes_ += n * sizeof(float);
  ++calls_;
  const float* mean = all_.data();
  at = 0;
  for (const auto& g : grads)
    if (!g.empty()) std::memcpy(g.data(), mean + at, g.size() * sizeof(float)), at += g.size();
}

std::string compare_across_ranks(MPI_Comm comm, uint64_t hash, const std::string& what) {
  int ranks = 1;
  check(MPI_Comm_size(comm, &ranks), "MPI_Comm_size");
  std::vector<uint64_t> all(static_cast<size_t>(ranks));
  check(MPI_Allgather(&hash, 1, MPI_UINT64_T, all.data(), 1, MPI_UINT64_T, comm), "MPI_Allgather");
  std::string differ;
  for (int r = 1; r < ranks; ++r)
    if (all[r] != all[0]) differ += (differ.empty() ? "" : ", ") + std::to_string(r);
  if (differ.empty()) return "";
  return what + " differs from rank 0's on rank(s) " + differ;
}

bool started_by_mpi_launcher() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
    if (std::getenv(v)) return true;
  return false;
}

MpiSession::MpiSession(int* argc, char*** argv) {
  if (!started_by_mpi_launcher()) return;
  int provided = 0;
  check(MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
  active_ = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks_);
  if (provided < MPI_THREAD_FUNNELED) {
    std::fprintf(stderr, "rcac (rank %d): this MPI library gives thread level %d, rcac needs MPI_THREAD_FUNNELED (%d)\n",
                 rank_, provided, MPI_THREAD_FUNNELED);
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  check(MPI_Comm_dup(MPI_COMM_WORLD, &comm_), "MPI_Comm_dup");
}

MpiSession::~MpiSession() {
  if (!active_) return;
  if (comm_ != MPI_COMM_NULL) MPI_Comm_free(&comm_);
  MPI_Finalize();
}

int MpiSession::finish(int rc, bool agreed, const char* who) {
  if (active_ && ranks_ > 1 && rc != 0 && !agreed) {
    std::fprintf(stderr, "%s (rank %d): exit status %d on this rank alone — ending every rank of the job (MPI_Abort)\n",
                 who, rank_, rc);
    std::fflush(stderr);
    MPI_Abort(MPI_COMM_WORLD, rc);
  }
  return rc;
}

}  // namespace rcac::learner
