// control.h — the control segment: run state and stop request, the replay-ratio counters, one slot per process
// (pid, role, heartbeat, status, counters), the learner's statistics and the recent evaluation results. Every
// field is a lock-free atomic written by one owner; evaluation records use a sequence word. rcac-inspect reads
// only this segment (and lane headers and frames).
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "ipc/segment.h"

namespace rcac::ipc {

inline constexpr uint32_t kControlLayoutVersion = 3;
inline constexpr int kMaxProcesses = 64;
inline constexpr int kEvalHistory = 16;
inline constexpr int kEvalEpisodes = 10;
inline constexpr int kMaxRanks = 64;  // rows of the ranks table (a run over more ranks shows the first 64)

enum class RunState : uint32_t { kStarting = 0, kCollecting, kTraining, kStopping, kStopped, kFailed };
enum class Role : uint32_t { kNone = 0, kLauncher, kLearner, kActor, kEvaluator };
enum class ProcStatus : uint32_t { kFree = 0, kStarting, kRunning, kWaiting, kStopped, kFailed };
const char* to_string(RunState s);
const char* to_string(Role r);
const char* to_string(ProcStatus s);

struct alignas(64) ProcessSlot {
  std::atomic<int64_t> pid;  // 0: free
  std::atomic<uint32_t> role;
  std::atomic<uint32_t> status;
  std::atomic<uint64_t> heartbeat_ns;  // CLOCK_MONOTONIC, shared by every process on the machine
  std::atomic<uint64_t> steps;
  std::atomic<uint64_t> episodes;
  std::atomic<uint64_t> weight_version;
  std::atomic<uint64_t> seed;
  std::atomic<double> last_return;
  std::atomic<double> rate;  // frames/s for actors, updates/s for the learner
  std::atomic<double> curious_share;
  std::atomic<uint32_t> lane;
  std::atomic<uint32_t> restarts;
  char pad[32];
};
static_assert(sizeof(ProcessSlot) == 128);
static_assert(std::atomic<double>::is_always_lock_free && std::atomic<int64_t>::is_always_lock_free);

struct alignas(64) LearnerStats {
  std::atomic<double> critic_loss, actor_loss, alpha_loss, rae_loss, cure_critic_loss, cure_actor_loss;
  std::atomic<double> alpha, alpha_cure, rcure_mean, rcure_max, q_mean, update_ms;
  std::atomic<uint64_t> published_version;
  std::atomic<uint64_t> sample_retries;     // samples drawn again because a slot changed while being copied
  std::atomic<uint64_t> checksum_failures;  // samples whose frame checksum did not match (must stay 0)
  char pad[8];
};
static_assert(sizeof(LearnerStats) % 64 == 0);

struct EvalResult {
  uint64_t env_steps = 0;
  uint64_t episodes = 0;  // returns[0 .. episodes) are valid
  double mean = 0, std = 0, min = 0, max = 0;
  double returns[kEvalEpisodes] = {};
};

struct alignas(64) EvalRecord {
  std::atomic<uint64_t> seq;  // odd while being written
  uint64_t pad0;
  EvalResult result;
};

// The limiter's schedule. A fresh run: nothing before init_steps agent steps, then a burst of init_steps updates,
// then `ratio` per agent step. A resumed run (resumed = true) starts from the checkpoint's counters (origin), lets
// the actors collect refill_steps agent steps first, then allows burst_updates at once (as given: 0 is none) and
// the ratio after them; resumed_schedule (ipc/limiter.h) gives the values that continue the fresh run's schedule.
struct LimiterParams {
  double ratio = 1.0;          // updates per agent step; 0 = no limit
  uint64_t init_steps = 1000;  // random steps before learning; the learner then does this many updates at once
  uint64_t slack = 8;          // how far actors may run ahead of the ratio, in agent steps
  // The init burst of a fresh run; 0: init_steps. A node of a run over N ranks collects init_steps / N agent steps
  // and its learner joins the run's burst of init_steps updates. A resumed run: the updates allowed at once after
  // the refill (the rest of the burst), taken as given.
  uint64_t burst_updates = 0;
  bool resumed = false;
  uint64_t origin_steps = 0, origin_updates = 0, refill_steps = 0;
};

// One rank's row of a run over several ranks, as the learners gathered it (every few seconds, when rank 0 asks).
struct RankRow {
  int64_t rank = 0, pid = 0;
  char host[64] = {};
  uint64_t updates = 0, agent_steps = 0;  // the rank's own: its learner's updates, its node's agent steps
  double agent_steps_per_s = 0;
  uint64_t param_hash = 0;  // the learner's state hash (equal on every rank)
};
// The ranks table (every node's control block holds the whole run's): a sequence word (odd while being written).
struct RanksSnapshot {
  uint64_t gathered_ns = 0;  // CLOCK_MONOTONIC of rank 0's machine
  uint64_t count = 0;        // rows valid
  RankRow rows[kMaxRanks];
};
struct alignas(64) RanksTable {
  std::atomic<uint64_t> seq;
  char pad[56];
  RanksSnapshot snapshot;  // copied in and out under seq (shm_copy.h)
};

struct alignas(64) ControlBlock {
  std::atomic<uint32_t> run_state;
  std::atomic<uint32_t> stop_requested;
  std::atomic<int64_t> launcher_pid;
  double ratio;  // the limiter's parameters, fixed at creation
  uint64_t init_steps;
  uint64_t slack;
  uint64_t origin_steps, origin_updates;  // the counters the schedule starts from (a resumed run's checkpoint)
  uint64_t refill_steps;                  // agent steps after the origin before the learner may update
  uint64_t burst_updates;                 // updates allowed at once when the refill is complete
  uint64_t action_repeat;                 // env steps per agent step (for inspectors)
  uint64_t target_agent_steps;            // this node's share of the run's length in agent steps; 0 = unbounded
  uint64_t rank, ranks;                   // this node's rank of a run over `ranks` (mpirun rcac-launch); 0 of 1
  char pad0[32];
  char task[32], mode[16], run_dir[208];  // for inspectors; NUL-terminated, fixed at creation
  alignas(64) std::atomic<uint64_t> agent_steps;  // all actors together
  alignas(64) std::atomic<uint64_t> updates;      // the learner's
  alignas(64) std::atomic<uint32_t> progress;     // futex word: bumped on every step or update
  std::atomic<uint32_t> waiters;
  alignas(64) LearnerStats learner;
  alignas(64) std::atomic<uint64_t> evals_written;
  EvalRecord evals[kEvalHistory];
  ProcessSlot procs[kMaxProcesses];
  RanksTable ranks_table;
};
static_assert(offsetof(ControlBlock, agent_steps) % 64 == 0 && offsetof(ControlBlock, updates) % 64 == 0);
static_assert(offsetof(ControlBlock, updates) - offsetof(ControlBlock, agent_steps) >= 64,
              "actors' and learner's hot counters on separate cache lines");

struct ControlConfig {
  std::string run_id;
  uint64_t config_hash = 0;
  LimiterParams limiter;
  uint64_t action_repeat = 1;
  uint64_t target_agent_steps = 0;
  uint64_t rank = 0, ranks = 1;
  std::string task, mode, run_dir;  // truncated to the block's fields
};

class Control {
 public:
  static Control create(const ControlConfig& c);
  static Control attach(const ControlConfig& c, Access access);
  // For inspectors that do not know the run's config hash: verifies everything else.
  static Control attach_any(const std::string& run_id, Access access);
  static SegmentSpec spec(const ControlConfig& c);

  ControlBlock& block() { return *block_; }
  const ControlBlock& block() const { return *block_; }
  // Claims a free process slot for pid (or the slot this pid already holds); -1 if all are taken.
  int claim_slot(Role role, int64_t pid);
  void release_slot(int slot, ProcStatus final_status);
  void heartbeat(int slot);
  void push_eval(const EvalResult& e);  // one writer (the evaluator)
  void write_ranks(const std::vector<RankRow>& rows);  // one writer (the node's learner)
  std::vector<RankRow> ranks(uint64_t* gathered_ns = nullptr) const;  // empty until the first gather
  // The run's agent steps: this node's × ranks (every node's limiter holds its share, the learners move in
  // lock-step, so the nodes stay within the limiter's slack of each other).
  uint64_t run_agent_steps() const;
  std::vector<EvalResult> evals() const;  // oldest first, only complete records
  bool stop_requested() const { return block_->stop_requested.load(std::memory_order_acquire) != 0; }
  void request_stop();
  Segment& segment() { return seg_; }

 private:
  explicit Control(Segment seg);
  Segment seg_;
  ControlBlock* block_;
};

uint64_t monotonic_ns();

}  // namespace rcac::ipc
