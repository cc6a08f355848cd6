// mpi_rank_group.cpp — the agreement, the comparisons and the ranks table's gather over MPI.
#include "learner/mpi_rank_group.h"

#include <sstream>
#include <stdexcept>

namespace rcac::learner {

namespace {
void check(int rc, const char* what) { check_mpi(rc, what); }

// Rank `root`'s string on every rank.
std::string broadcast(MPI_Comm comm, int root, const std::string& mine, int me) {
  uint64_t n = me == root ? mine.size() : 0;
  check(MPI_Bcast(&n, 1, MPI_UINT64_T, root, comm), "MPI_Bcast");
  std::string s = me == root ? mine : std::string(n, '\0');
  if (n) check(MPI_Bcast(s.data(), static_cast<int>(n), MPI_CHAR, root, comm), "MPI_Bcast");
  return s;
}

std::vector<std::string> split_lines(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}
}  // namespace

MpiRankGroup::MpiRankGroup(MPI_Comm comm) : comm_(comm), reducer_(comm) {}

Agreement MpiRankGroup::agree(bool stop, bool ready, bool gather) {
  int v[3] = {stop ? 1 : 0, ready ? 0 : 1, gather ? 1 : 0};  // MAX: any stop, any not ready, any gather
  check(MPI_Allreduce(MPI_IN_PLACE, v, 3, MPI_INT, MPI_MAX, comm_), "MPI_Allreduce");
  return {v[0] != 0, v[1] == 0, v[2] != 0};
}

std::string MpiRankGroup::compare_lines(const std::string& lines, const std::string& what) {
  const std::string ref = broadcast(comm_, 0, lines, rank());
  // This rank's first line that differs from rank 0's, as "key: value here, value on rank 0".
  std::string first;
  if (ref != lines) {
    const auto a = split_lines(lines), b = split_lines(ref);
    for (size_t i = 0; i < std::max(a.size(), b.size()) && first.empty(); ++i) {
      const std::string x = i < a.size() ? a[i] : "", y = i < b.size() ? b[i] : "";
      if (x == y) continue;
      const std::string key = (x.empty() ? y : x).substr(0, (x.empty() ? y : x).find('='));
      auto val = [&](const std::string& l) { return l.empty() ? std::string("(missing)") : l.substr(l.find('=') + 1); };
      first = "'" + key + "' is " + val(x) + " on rank " + std::to_string(rank()) + ", " + val(y) + " on rank 0";
    }
    if (first.empty()) first = "differs";
  }
  std::vector<int> flags(static_cast<size_t>(ranks()));
  int mine = first.empty() ? 0 : 1;
  check(MPI_Allgather(&mine, 1, MPI_INT, flags.data(), 1, MPI_INT, comm_), "MPI_Allgather");
  int lowest = -1;
  std::string differ;
  for (int r = 0; r < ranks(); ++r)
    if (flags[r]) {
      if (lowest < 0) lowest = r;
      differ += (differ.empty() ? "" : ", ") + std::to_string(r);
    }
  if (lowest < 0) return "";
  const std::string detail = broadcast(comm_, lowest, first, rank());
  return what + " differs from rank 0's on rank(s) " + differ + ": " + detail;
}

std::string MpiRankGroup::compare_value(uint64_t value, const std::string& what) {
  return compare_across_ranks(comm_, value, what);
}

std::vector<ipc::RankRow> MpiRankGroup::gather(const ipc::RankRow& mine) {
  std::vector<ipc::RankRow> all(static_cast<size_t>(ranks()));
  check(MPI_Allgather(&mine, sizeof mine, MPI_BYTE, all.data(), sizeof mine, MPI_BYTE, comm_), "MPI_Allgather");
  return all;
}

}  // namespace rcac::learner
