// diagnostics.cpp — the coverage scan over the replay's rings and diagnostics.csv.
#include "learner/diagnostics.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstring>
#include <cmath>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <vector>

#include "common/eval_csv.h"
#include "ipc/shm_copy.h"
#include "learner/rae_loss.h"

namespace rcac::learner {

CoverageGrid replay_coverage(const ipc::Replay& replay, const CoverageSpec& spec) {
  const ipc::ReplayHeader& h = replay.header();
  if (h.positions == 0 || static_cast<int>(h.positions) != spec.qpos_size)
    throw std::invalid_argument("the replay keeps " + std::to_string(h.positions) + " positions per slot; " +
                                spec.task + "'s coverage needs " + std::to_string(spec.qpos_size));
  CoverageGrid grid(spec);
  std::vector<float> q(h.positions);
  for (uint32_t l = 0; l < h.lanes; ++l) {
    const uint64_t committed = replay.committed(l);
    const uint64_t lo = committed > h.slots_per_lane ? committed - h.slots_per_lane : 0;
    for (uint64_t k = lo; k < committed; ++k) {
      ipc::SlotMeta* s = replay.slot(l, k);
      const uint64_t seq = s->seq.load(std::memory_order_acquire);
      if (seq != 2 * k + 2) continue;  // being rewritten by a newer index
      alignas(8) unsigned char body[ipc::kMetaBody];
      ipc::shm_load(body, reinterpret_cast<char*>(s) + 8, ipc::kMetaBody);
      ipc::shm_load_bytes(reinterpret_cast<uint8_t*>(q.data()), replay.positions_of(s), 4ull * h.positions);
      std::atomic_thread_fence(std::memory_order_acquire);
      if (s->seq.load(std::memory_order_relaxed) != seq) continue;
      uint32_t flags;
      std::memcpy(&flags, body + offsetof(ipc::SlotMeta, flags) - 8, 4);
      grid.add(q.data(), static_cast<ActionSource>((flags & ipc::kSourceMask) >> ipc::kSourceShift));
    }
  }
  return grid;
}

DiagnosticsRow take_diagnostics(const ipc::Replay& replay, const std::string& task, RcacLearner& learner,
                                const uint8_t* probe, int n_probe, RcureWindow& window) {
  DiagnosticsRow d;
  d.updates = learner.updates();
  const CoverageGrid g = replay_coverage(replay, coverage_spec(task));
  d.transitions = g.states();
  d.states_task = g.states_task(), d.states_cure = g.states_curious();
  d.coverage_all = g.share_all(), d.coverage_task = g.share_task(), d.coverage_cure = g.share_curious();
  d.coverage_task_only = g.share_task_only(), d.coverage_cure_only = g.share_curious_only();
  d.matched = g.matched(kMatchedSeed);
  d.exclusive = g.exclusive(kMatchedSeed);
  if (probe && n_probe > 0) d.probe_error = learner.probe_objective(probe, n_probe);
  d.probe_floor = rae_dither_floor(static_cast<int>(learner.config().rae_bits));
  d.rcure = window.totals();
  for (int k = 0; k < kActionSources; ++k) {
    d.rcure_states[k] = window.of(static_cast<ActionSource>(k));
    if (!window.complete()) d.rcure_states[k].se = d.rcure_states[k].se_new = std::numeric_limits<double>::quiet_NaN();
  }
  window.clear();
  return d;
}

bool curious_acted(const DiagnosticsRow& r) {
  return r.states_cure > 0 || r.rcure.count(ActionSource::kCurious) > 0;
}

std::string describe(const DiagnosticsRow& r) {
  char cure[64] = "—";
  if (curious_acted(r))
    std::snprintf(cure, sizeof cure, "%.3f, only π_cure %.3f, only π_task %.3f", r.coverage_cure, r.coverage_cure_only,
                  r.coverage_task_only);
  char line[256];
  std::snprintf(line, sizeof line,
                "diagnostics at %lld env steps: coverage %.3f (task %.3f, cure %s) | probe error %.5f (floor %.1e)",
                static_cast<long long>(r.env_steps), r.coverage_all, r.coverage_task, cure, r.probe_error,
                r.probe_floor);
  return line;
}

// Columns are only ever appended (readers go by name; files written before a column existed still read).
const char* DiagnosticsCsv::header() {
  return "env_steps,agent_steps,updates,transitions,coverage,coverage_task,coverage_cure,probe_error,"
         "rcure_random,rcure_task,rcure_cure,n_random,n_task,n_cure,"
         "rcure_reset,n_reset,states_task,states_cure,coverage_task_only,coverage_cure_only,"
         "coverage_task_matched,coverage_cure_matched,states_matched,cure_acted,probe_floor,"
         "rcure_new_random,rcure_new_task,rcure_new_cure,rcure_new_reset,"
         "excl_task_matched,excl_cure_matched,excl_cure_matched_sd,excl_cure_null,excl_cure_p,"
         "distinct_random,distinct_task,distinct_cure,distinct_reset,"
         "rcure_se_random,rcure_se_task,rcure_se_cure,rcure_se_reset,"
         "rcure_new_se_random,rcure_new_se_task,rcure_new_se_cure,rcure_new_se_reset";
}

namespace {
// A file written by an older rcac, resumed by this one. Its columns a prefix of today's (columns are only ever
// appended): rewritten in place under today's header, each old row padded with "nan" for the columns it lacks (not
// measured then; every reader shows nan as missing), through a temporary file renamed over it, so the run's rows stay
// one file. Other columns: kept aside as <name>.v1.csv, so that no file ever holds rows of two layouts under one
// header; the run's new rows start a new file.
std::string set_aside_other_layout(const std::string& path) {
  std::ifstream in(path);
  std::string first;
  const std::string now = DiagnosticsCsv::header();
  if (in && std::getline(in, first) && !first.empty() && first != now) {
    if (now.compare(0, first.size() + 1, first + ",") == 0) {
      const auto count = [](const std::string& l) { return std::count(l.begin(), l.end(), ',') + 1; };
      std::string pad;
      for (auto k = count(first); k < count(now); ++k) pad += ",nan";
      const std::string tmp = path + ".upgrade." + std::to_string(::getpid());
      {
        std::ofstream out(tmp, std::ios::trunc);
        out << now << "\n";
        for (std::string line; std::getline(in, line);)
          if (!line.empty() && count(line) == count(first)) out << line << pad << "\n";  // a torn last line: dropped
        out.flush();
        if (!out) throw std::runtime_error("cannot rewrite " + path + " under today's columns (" + tmp + ")");
      }
      in.close();
      if (std::rename(tmp.c_str(), path.c_str()) != 0)
        throw std::runtime_error("cannot replace " + path + " with its rewrite " + tmp);
      return path;
    }
    in.close();
    std::string aside = path.substr(0, path.size() - 4) + ".v1.csv";
    for (int k = 2; std::ifstream(aside).good(); ++k) aside = path.substr(0, path.size() - 4) + ".v" + std::to_string(k) + ".csv";
    std::rename(path.c_str(), aside.c_str());
  }
  return path;
}
}  // namespace

DiagnosticsCsv::DiagnosticsCsv(const std::string& path)
    : f_(open_append(set_aside_other_layout(path), std::string(header()) + "\n")) {}
DiagnosticsCsv::~DiagnosticsCsv() {
  if (f_) std::fclose(f_);
}

void DiagnosticsCsv::add(const DiagnosticsRow& r) {
  using S = ActionSource;
  const RcureBySource& q = r.rcure;
  std::fprintf(f_, "%lld,%lld,%lld,%llu,%.6f,%.6f,%.6f,%.8f,%.8f,%.8f,%.8f,%lld,%lld,%lld,",
               static_cast<long long>(r.env_steps), static_cast<long long>(r.agent_steps),
               static_cast<long long>(r.updates), static_cast<unsigned long long>(r.transitions), r.coverage_all,
               r.coverage_task, r.coverage_cure, r.probe_error, q.mean(S::kRandom), q.mean(S::kTask),
               q.mean(S::kCurious), static_cast<long long>(q.count(S::kRandom)),
               static_cast<long long>(q.count(S::kTask)), static_cast<long long>(q.count(S::kCurious)));
  std::fprintf(f_, "%.8f,%lld,%llu,%llu,%.6f,%.6f,%.6f,%.6f,%llu,%d,%.8f,", q.mean(S::kReset),
               static_cast<long long>(q.count(S::kReset)), static_cast<unsigned long long>(r.states_task),
               static_cast<unsigned long long>(r.states_cure), r.coverage_task_only, r.coverage_cure_only,
               r.matched.task, r.matched.cure, static_cast<unsigned long long>(r.matched.n),
               curious_acted(r) ? 1 : 0, r.probe_floor);
  std::fprintf(f_, "%.8f,%.8f,%.8f,%.8f,", q.mean_newest(S::kRandom), q.mean_newest(S::kTask),
               q.mean_newest(S::kCurious), q.mean_newest(S::kReset));
  const CoverageGrid::Exclusive& e = r.exclusive;
  std::fprintf(f_, "%.6f,%.6f,%.6f,%.6f,%.6f", e.task, e.cure, e.cure_sd, e.cure_null, e.cure_p);
  // Sources in the header's order (random, task, cure, reset); a standard error of fewer than 2 states: nan.
  constexpr S order[kActionSources] = {S::kRandom, S::kTask, S::kCurious, S::kReset};
  for (S s : order) std::fprintf(f_, ",%lld", static_cast<long long>(r.rcure_states[static_cast<int>(s)].states));
  auto se = [&](double v) { std::isnan(v) ? std::fputs(",nan", f_) : std::fprintf(f_, ",%.8f", v); };
  for (S s : order) se(r.rcure_states[static_cast<int>(s)].se);
  for (S s : order) se(r.rcure_states[static_cast<int>(s)].se_new);
  std::fputc('\n', f_);
  std::fflush(f_);
}

}  // namespace rcac::learner
