// diagnostics.cpp — the coverage scan over the replay's rings and diagnostics.csv.
#include "learner/diagnostics.h"

#include <atomic>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "common/eval_csv.h"
#include "ipc/shm_copy.h"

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
                                const uint8_t* probe, int n_probe, RcureBySource& window) {
  DiagnosticsRow d;
  d.updates = learner.updates();
  const CoverageGrid g = replay_coverage(replay, coverage_spec(task));
  d.transitions = g.states();
  d.coverage_all = g.share_all(), d.coverage_task = g.share_task(), d.coverage_cure = g.share_curious();
  if (probe && n_probe > 0) d.probe_error = learner.probe_objective(probe, n_probe);
  d.rcure = window;
  window = {};
  return d;
}

bool curious_acted(const DiagnosticsRow& r) {
  return r.coverage_cure > 0 || r.rcure.n[static_cast<int>(ActionSource::kCurious)] > 0;
}

std::string describe(const DiagnosticsRow& r) {
  char cure[16] = "—";
  if (curious_acted(r)) std::snprintf(cure, sizeof cure, "%.3f", r.coverage_cure);
  char line[160];
  std::snprintf(line, sizeof line, "diagnostics at %lld env steps: coverage %.3f (task %.3f, cure %s) | probe error %.5f",
                static_cast<long long>(r.env_steps), r.coverage_all, r.coverage_task, cure, r.probe_error);
  return line;
}

const char* DiagnosticsCsv::header() {
  return "env_steps,agent_steps,updates,transitions,coverage,coverage_task,coverage_cure,probe_error,"
         "rcure_random,rcure_task,rcure_cure,n_random,n_task,n_cure";
}

DiagnosticsCsv::DiagnosticsCsv(const std::string& path) : f_(open_append(path, std::string(header()) + "\n")) {}
DiagnosticsCsv::~DiagnosticsCsv() {
  if (f_) std::fclose(f_);
}

void DiagnosticsCsv::add(const DiagnosticsRow& r) {
  std::fprintf(f_, "%lld,%lld,%lld,%llu,%.6f,%.6f,%.6f,%.8f,%.8f,%.8f,%.8f,%lld,%lld,%lld\n",
               static_cast<long long>(r.env_steps), static_cast<long long>(r.agent_steps),
               static_cast<long long>(r.updates), static_cast<unsigned long long>(r.transitions), r.coverage_all,
               r.coverage_task, r.coverage_cure, r.probe_error, r.rcure.mean(ActionSource::kRandom),
               r.rcure.mean(ActionSource::kTask), r.rcure.mean(ActionSource::kCurious),
               static_cast<long long>(r.rcure.n[0]), static_cast<long long>(r.rcure.n[1]),
               static_cast<long long>(r.rcure.n[2]));
  std::fflush(f_);
}

}  // namespace rcac::learner
