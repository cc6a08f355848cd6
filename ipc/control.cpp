// control.cpp — slot claiming (CAS on the pid), heartbeats, evaluation records under a sequence word.
#include "ipc/control.h"

#include <time.h>

#include <algorithm>
#include <cstdio>
#include <cstring>

#include "ipc/futex.h"
#include "ipc/shm_copy.h"

namespace rcac::ipc {

const char* to_string(RunState s) {
  static const char* names[] = {"starting", "collecting", "training", "stopping", "stopped", "failed"};
  return static_cast<uint32_t>(s) < 6 ? names[static_cast<uint32_t>(s)] : "?";
}
const char* to_string(Role r) {
  static const char* names[] = {"-", "launcher", "learner", "actor", "evaluator"};
  return static_cast<uint32_t>(r) < 5 ? names[static_cast<uint32_t>(r)] : "?";
}
const char* to_string(ProcStatus s) {
  static const char* names[] = {"free", "starting", "running", "waiting", "stopped", "failed"};
  return static_cast<uint32_t>(s) < 6 ? names[static_cast<uint32_t>(s)] : "?";
}

uint64_t monotonic_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<uint64_t>(ts.tv_sec) * 1000000000ull + static_cast<uint64_t>(ts.tv_nsec);
}

SegmentSpec Control::spec(const ControlConfig& c) {
  SegmentSpec s;
  s.run_id = c.run_id;
  s.kind = SegmentKind::kControl;
  s.layout_version = kControlLayoutVersion;
  s.config_hash = c.config_hash;
  s.record_sizes = {sizeof(ControlBlock), sizeof(ProcessSlot), sizeof(EvalRecord), kMaxProcesses, kEvalHistory, 0};
  s.payload_bytes = sizeof(ControlBlock);
  return s;
}

Control::Control(Segment seg) : seg_(std::move(seg)), block_(static_cast<ControlBlock*>(seg_.payload())) {}

Control Control::create(const ControlConfig& c) {
  Segment seg = Segment::create(spec(c));
  auto* b = new (seg.payload()) ControlBlock{};
  b->ratio = c.limiter.ratio;
  b->init_steps = c.limiter.init_steps;
  b->slack = c.limiter.slack;
  if (c.limiter.resumed) {
    b->origin_steps = c.limiter.origin_steps, b->origin_updates = c.limiter.origin_updates;
    b->refill_steps = c.limiter.refill_steps, b->burst_updates = c.limiter.burst_updates;
  } else {
    b->origin_steps = b->origin_updates = 0;
    b->refill_steps = c.limiter.init_steps;
    b->burst_updates = c.limiter.burst_updates ? c.limiter.burst_updates : c.limiter.init_steps;
  }
  b->agent_steps.store(b->origin_steps, std::memory_order_relaxed);
  b->updates.store(b->origin_updates, std::memory_order_relaxed);
  b->action_repeat = c.action_repeat;
  b->target_agent_steps = c.target_agent_steps;
  b->rank = c.rank, b->ranks = std::max<uint64_t>(1, c.ranks);
  auto put = [](char* dst, size_t n, const std::string& v) { std::snprintf(dst, n, "%s", v.c_str()); };
  put(b->task, sizeof b->task, c.task), put(b->mode, sizeof b->mode, c.mode), put(b->run_dir, sizeof b->run_dir, c.run_dir);
  seg.mark_ready();
  return Control(std::move(seg));
}

Control Control::attach(const ControlConfig& c, Access access) { return Control(Segment::attach(spec(c), access)); }

Control Control::attach_any(const std::string& run_id, Access access) {
  Segment probe = Segment::open_any(run_id, SegmentKind::kControl, Access::kReadOnly);
  ControlConfig c;
  c.run_id = run_id;
  c.config_hash = probe.header().config_hash;
  return attach(c, access);
}

int Control::claim_slot(Role role, int64_t pid) {
  for (int i = 0; i < kMaxProcesses; ++i)
    if (block_->procs[i].pid.load(std::memory_order_acquire) == pid) return i;
  for (int i = 0; i < kMaxProcesses; ++i) {
    ProcessSlot& s = block_->procs[i];
    int64_t expected = 0;
    if (s.pid.compare_exchange_strong(expected, pid, std::memory_order_acq_rel)) {
      s.role.store(static_cast<uint32_t>(role), std::memory_order_relaxed);
      s.status.store(static_cast<uint32_t>(ProcStatus::kStarting), std::memory_order_relaxed);
      s.heartbeat_ns.store(monotonic_ns(), std::memory_order_release);
      return i;
    }
  }
  return -1;
}

void Control::release_slot(int slot, ProcStatus final_status) {
  ProcessSlot& s = block_->procs[slot];
  s.status.store(static_cast<uint32_t>(final_status), std::memory_order_relaxed);
  s.pid.store(0, std::memory_order_release);
}

void Control::heartbeat(int slot) { block_->procs[slot].heartbeat_ns.store(monotonic_ns(), std::memory_order_release); }

void Control::request_stop() {
  block_->stop_requested.store(1, std::memory_order_release);
  block_->progress.fetch_add(1, std::memory_order_release);
  futex_wake_all(&block_->progress);  // waiting processes see the stop at once
}

void Control::push_eval(const EvalResult& e) {
  const uint64_t n = block_->evals_written.load(std::memory_order_relaxed);
  EvalRecord& r = block_->evals[n % kEvalHistory];
  const uint64_t seq = (r.seq.load(std::memory_order_relaxed) + 1) & ~uint64_t{1};  // even, even after a crash
  r.seq.store(seq + 1, std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_release);
  shm_store(&r.result, &e, sizeof(EvalResult));
  r.seq.store(seq + 2, std::memory_order_release);
  block_->evals_written.store(n + 1, std::memory_order_release);
}

std::vector<EvalResult> Control::evals() const {
  std::vector<EvalResult> out;
  const uint64_t n = block_->evals_written.load(std::memory_order_acquire);
  for (uint64_t i = n > kEvalHistory ? n - kEvalHistory : 0; i < n; ++i) {
    const EvalRecord& r = block_->evals[i % kEvalHistory];
    const uint64_t s1 = r.seq.load(std::memory_order_acquire);
    EvalResult e;
    shm_load(&e, &r.result, sizeof(EvalResult));
    std::atomic_thread_fence(std::memory_order_acquire);
    if (!(s1 & 1) && r.seq.load(std::memory_order_relaxed) == s1) out.push_back(e);
  }
  return out;
}

void Control::write_ranks(const std::vector<RankRow>& rows) {
  RanksSnapshot snap;
  snap.gathered_ns = monotonic_ns();
  snap.count = std::min<uint64_t>(rows.size(), kMaxRanks);
  for (uint64_t i = 0; i < snap.count; ++i) snap.rows[i] = rows[i];
  RanksTable& t = block_->ranks_table;
  const uint64_t seq = (t.seq.load(std::memory_order_relaxed) + 1) & ~uint64_t{1};
  t.seq.store(seq + 1, std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_release);
  shm_store(&t.snapshot, &snap, sizeof snap);
  t.seq.store(seq + 2, std::memory_order_release);
}

std::vector<RankRow> Control::ranks(uint64_t* gathered_ns) const {
  const RanksTable& t = block_->ranks_table;
  for (int attempt = 0; attempt < 100; ++attempt) {
    const uint64_t s1 = t.seq.load(std::memory_order_acquire);
    if (s1 & 1) continue;
    RanksSnapshot snap;
    shm_load(&snap, &t.snapshot, sizeof snap);
    std::atomic_thread_fence(std::memory_order_acquire);
    if (t.seq.load(std::memory_order_relaxed) != s1) continue;
    if (gathered_ns) *gathered_ns = snap.gathered_ns;
    return {snap.rows, snap.rows + std::min<uint64_t>(snap.count, kMaxRanks)};
  }
  return {};
}

uint64_t Control::run_agent_steps() const {
  return block_->agent_steps.load(std::memory_order_acquire) * std::max<uint64_t>(1, block_->ranks);
}

}  // namespace rcac::ipc
