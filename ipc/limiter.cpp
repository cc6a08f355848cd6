// limiter.cpp — the waits re-check their condition after every wake-up and never miss one: the futex word is read
// before the condition, so progress made in between makes futex_wait return at once.
#include "ipc/limiter.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "ipc/futex.h"

namespace rcac::ipc {

namespace {
constexpr uint64_t kUnlimited = std::numeric_limits<uint64_t>::max() / 4;
}

// With origin (S0, U0), refill R and burst B: updates(s) = U0 for s < S0 + R, else U0 + B + ⌊ratio·(s − S0 − R)⌋;
// steps(u) = S0 + R + slack for u < U0 + B, else S0 + R + ⌊(u − U0 − B)/ratio⌋ + slack. A fresh run has
// S0 = U0 = 0 and R = B = init_steps (SAC-AE's schedule).
uint64_t ReplayRatioLimiter::allowed_updates(uint64_t steps) const {
  if (b_.ratio <= 0) return kUnlimited;
  const uint64_t start = b_.origin_steps + b_.refill_steps;
  if (steps < start) return b_.origin_updates;
  return b_.origin_updates + b_.burst_updates +
         static_cast<uint64_t>(std::floor(b_.ratio * static_cast<double>(steps - start)));
}

uint64_t ReplayRatioLimiter::allowed_steps(uint64_t updates) const {
  if (b_.ratio <= 0) return kUnlimited;
  const uint64_t start = b_.origin_steps + b_.refill_steps;
  const uint64_t after_burst = b_.origin_updates + b_.burst_updates;
  if (updates < after_burst) return start + b_.slack;
  return start + static_cast<uint64_t>(std::floor(static_cast<double>(updates - after_burst) / b_.ratio)) + b_.slack;
}

LimiterParams resumed_schedule(const LimiterParams& fresh, uint64_t steps, uint64_t updates, bool replay_restored) {
  LimiterParams r = fresh;
  r.resumed = true;
  r.origin_steps = steps, r.origin_updates = updates;
  const uint64_t init = fresh.init_steps, burst = fresh.burst_updates ? fresh.burst_updates : fresh.init_steps;
  // The fresh schedule's allowance once the warm-up is complete (at the checkpoint, or at the warm-up's end): the
  // rest of the init burst, and the updates the ratio allowed past it that the checkpoint had not done — at most
  // the limiter's slack's worth (what an uninterrupted run can owe), so that a ratio changed on resume (a resumable
  // key) applies from the resume on, never to the steps already taken.
  const uint64_t learn_from = std::max(steps, init);
  const uint64_t rest_of_burst = updates < burst ? burst - updates : 0;
  uint64_t owed = 0;
  if (fresh.ratio > 0) {
    const uint64_t allowed =
        burst + static_cast<uint64_t>(std::floor(fresh.ratio * static_cast<double>(learn_from - init)));
    const uint64_t done = std::max(updates, burst);
    const uint64_t cap = static_cast<uint64_t>(std::ceil(fresh.ratio * static_cast<double>(fresh.slack + 1)));
    owed = allowed > done ? std::min(allowed - done, cap) : 0;
  }
  r.burst_updates = rest_of_burst + owed;
  r.refill_steps = !replay_restored ? init : steps < init ? init - steps : 0;
  return r;
}

SchedulePhase schedule_phase(const ControlBlock& b, uint64_t agent_steps, uint64_t updates) {
  SchedulePhase p;
  p.resumed = b.origin_steps > 0 || b.origin_updates > 0;
  if (b.ratio <= 0) return p;
  const uint64_t start = b.origin_steps + b.refill_steps;
  if (agent_steps < start) {
    p.kind = SchedulePhase::kWarmup;
    if (start == b.init_steps) {  // the warm-up itself (fresh, or resumed inside it with the replay restored)
      p.resumed = false;
      p.done = agent_steps, p.total = b.init_steps;
    } else {  // a refill of a replay that did not come back
      p.done = agent_steps - std::min(agent_steps, b.origin_steps), p.total = b.refill_steps;
    }
  } else if (updates < b.origin_updates + b.burst_updates) {
    p.kind = SchedulePhase::kBurst;
    p.done = updates - std::min(updates, b.origin_updates), p.total = b.burst_updates;
  }
  return p;
}

const char* phase_name(const SchedulePhase& p) {
  switch (p.kind) {
    case SchedulePhase::kWarmup: return p.resumed ? "refill" : "warm-up";
    case SchedulePhase::kBurst: return p.resumed ? "rest of the init burst" : "init burst";
    case SchedulePhase::kRatio: return "at the ratio";
  }
  return "";
}

template <class Pred>
bool ReplayRatioLimiter::wait(Pred ready, int64_t timeout_us) {
  const uint64_t deadline = monotonic_ns() + static_cast<uint64_t>(timeout_us) * 1000;
  for (;;) {
    const uint32_t seen = b_.progress.load(std::memory_order_acquire);
    if (b_.stop_requested.load(std::memory_order_acquire)) return false;
    if (ready()) return true;
    const uint64_t now = monotonic_ns();
    if (now >= deadline) return false;
    b_.waiters.fetch_add(1, std::memory_order_acq_rel);
    futex_wait(&b_.progress, seen, std::min<int64_t>((deadline - now) / 1000 + 1, 100000));
    b_.waiters.fetch_sub(1, std::memory_order_acq_rel);
  }
}

void ReplayRatioLimiter::notify() {
  b_.progress.fetch_add(1, std::memory_order_acq_rel);
  if (b_.waiters.load(std::memory_order_acquire) > 0) futex_wake_all(&b_.progress);
}

bool ReplayRatioLimiter::wait_for_update(uint64_t next_update, int64_t timeout_us) {
  return wait([&] { return next_update <= allowed_updates(b_.agent_steps.load(std::memory_order_acquire)); },
              timeout_us);
}

void ReplayRatioLimiter::update_done() {
  b_.updates.fetch_add(1, std::memory_order_acq_rel);
  notify();
}

bool ReplayRatioLimiter::wait_for_step(int64_t timeout_us) {
  return wait([&] {
    return b_.agent_steps.load(std::memory_order_acquire) <
           allowed_steps(b_.updates.load(std::memory_order_acquire));
  }, timeout_us);
}

void ReplayRatioLimiter::step_done(uint64_t n) {
  b_.agent_steps.fetch_add(n, std::memory_order_acq_rel);
  notify();
}

}  // namespace rcac::ipc
