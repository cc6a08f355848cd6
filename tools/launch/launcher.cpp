// launcher.cpp — rcac-launch's run in five steps, each its own function: check (refusals, stale segments), create
// segments, spawn, supervise (reap, restart, end, status line) and stop through one path that waits for the
// learner's final checkpoint; the segments are removed however it ends.
#include "tools/launch/launcher.h"

#include <sys/statvfs.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <deque>
#include <filesystem>
#include <memory>
#include <optional>
#include <set>
#include <thread>

#include "actor/environment.h"
#include "common/coverage.h"
#include "common/eval_csv.h"
#include "common/logging.h"
#include "common/stop_signals.h"
#include "common/policy.h"
#include "common/run_folder_lock.h"
#include "ipc/control.h"
#include "ipc/gallery.h"
#include "ipc/limiter.h"
#include "ipc/replay.h"
#include "ipc/run_id.h"
#include "ipc/weight_board.h"
#include "learner/checkpoint.h"
#include "tools/launch/child_process.h"
#include "tools/launch/cpu_binding.h"
#include "tools/launch/launch_resume.h"
#include "tools/launch/early_learner.h"
#include "tools/cli/format.h"
#include "tools/cli/run_files.h"
#include "tools/launch/segment_guard.h"

namespace rcac::tools {

namespace fs = std::filesystem;

namespace {
std::atomic<int> g_signal{0};
void on_signal(int s) { g_signal.store(s); }

double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

struct Child {
  std::string name;
  ipc::Role role = ipc::Role::kNone;
  int lane = -1;
  pid_t pid = 0;
  bool running = false, done = false;
  int restarts = 0;
  double restart_at = -1;
};

// The console: log lines, and one status line refreshed in place on a terminal (a line every 10 s otherwise).
class Console {
 public:
  // rank > 0 of a run over MPI: only warnings and errors reach the console (prefixed with the rank), no status
  // line — mpirun merges every rank's output into one terminal.
  Console(bool on, spdlog::logger& log, int rank = 0)
      : on_(on), tty_(isatty(STDOUT_FILENO)), rank_(rank), log_(log),
        prefix_(rank > 0 ? "rcac-launch (rank " + std::to_string(rank) + "): " : "rcac-launch: ") {}
  void say(spdlog::level::level_enum lvl, const std::string& msg) {
    log_.log(lvl, msg);
    if (!on_ || (rank_ > 0 && lvl < spdlog::level::warn)) return;
    close_status();
    std::fprintf(lvl >= spdlog::level::warn ? stderr : stdout, "%s%s\n", prefix_.c_str(), msg.c_str());
    std::fflush(stdout);
  }
  void status(const std::string& s, double now) {
    if (!on_ || rank_ > 0) return;
    if (tty_) {
      std::printf("\r\033[K%s", s.c_str());
      std::fflush(stdout);
      open_ = true;
    } else if (now - last_ >= 10.0) {
      std::printf("%s\n", s.c_str());
      std::fflush(stdout);
      last_ = now;
    }
  }
  void close_status() {
    if (open_) std::printf("\n");
    open_ = false;
  }

 private:
  bool on_, tty_, open_ = false;
  int rank_;
  double last_ = -1e9;
  spdlog::logger& log_;
  std::string prefix_;
};

// The segments of one run, removed when the launcher ends however it ends (short of SIGKILL: then the next
// launch reports them as stale and removes them).
struct RunSegments {
  std::string run_id;
  std::unique_ptr<ipc::Control> control;
  std::unique_ptr<ipc::Replay> replay;
  std::unique_ptr<ipc::WeightBoard> weights, gallery;
  ~RunSegments() {
    control.reset(), replay.reset(), weights.reset(), gallery.reset();
    for (ipc::SegmentKind k : ipc::kAllSegmentKinds) ipc::Segment::remove(run_id, k);
  }
};

void check_shm_space(uint64_t bytes) {
  struct statvfs v {};
  if (statvfs("/dev/shm", &v) != 0) return;
  const double free_b = static_cast<double>(v.f_bavail) * static_cast<double>(v.f_frsize);
  if (static_cast<double>(bytes) > free_b)
    throw ConfigError("the replay needs " + std::to_string(bytes >> 20) + " MiB of shared memory, /dev/shm has " +
                      std::to_string(static_cast<uint64_t>(free_b) >> 20) +
                      " MiB free: lower replay_capacity or image_size, or enlarge /dev/shm");
}
}  // namespace

void install_launch_signal_handlers() { install_stop_signals(on_signal); }

namespace {

// 1. Check. Refuses a fresh run over an existing one, missing sibling binaries and a live run of this directory;
// removes this run's stale segments (a crashed launcher's) and reports other runs'. Returns the exit status to
// stop with (2), or 0 to go on. Creates nothing but the run directory.
int check_launch(const LaunchOptions& o, const std::string& run_id, const std::string& bin, Console& con) {
  for (const char* b : {"rcac-learner", "rcac-actor"})
    if (!fs::exists(bin + "/" + b)) {
      con.say(spdlog::level::err,
              std::string(b) + " is not in " + bin + " (build every target: cmake --build --preset release)");
      return 2;
    }
  // Other runs' stale segments are only reported: they are not this launcher's to judge (`rcac-inspect --clean`).
  // This run directory's stale segments, whatever rank left them on this node (a scheduler's kill leaves every
  // node's; this node may now be another rank's).
  for (const auto& s : ipc::remove_stale_segments_of_run(ipc::run_id_for(o.run_dir)))
    con.say(spdlog::level::warn, "removed the stale " + std::string(ipc::to_string(s.kind)) + " segment of run " +
                                     s.run_id + " (its creator, pid " + std::to_string(s.creator_pid) + ", is gone)");
  std::set<std::string> others;
  for (const auto& s : ipc::find_stale_segments()) others.insert(s.run_id);
  for (const auto& r : others)
    con.say(spdlog::level::warn, "run " + r + " left stale segments in /dev/shm (its creator is gone): " +
                                     "rcac-inspect --clean " + r + " removes them");
  try {
    ipc::Control live = ipc::Control::attach_any(run_id, ipc::Access::kReadOnly);
    con.say(spdlog::level::err, "run " + run_id + " of " + o.run_dir + " is live (launcher pid " +
                                    std::to_string(live.block().launcher_pid.load()) +
                                    "): watch it with rcac-inspect " + run_id + " or stop that launcher first");
    return 2;
  } catch (const ipc::SegmentError& e) {
    if (e.code != ipc::SegmentError::Code::kNotFound) {
      con.say(spdlog::level::err, std::string("cannot check for a live run: ") + e.what());
      return 2;
    }
  }
  return 0;
}

// 2. Segments: control (with the limiter's schedule, fresh or resumed), replay (restored from the checkpoint when
// it holds one that fits), weight board and, for pixel runs, the gallery. Throws ConfigError (not enough shared
// memory) or ipc::SegmentError; whatever was created is removed by `seg`'s destructor.
void create_segments(RunSegments& seg, const TrainConfig& c, const std::string& dir, bool resume, ResumeState& rs,
                     int A, int obs_dim, int rank, int ranks, Console& con) {
  const uint64_t hash = config_hash(c);
  ipc::ReplayConfig rc;
  rc.run_id = seg.run_id, rc.config_hash = hash;
  rc.lanes = static_cast<uint32_t>(c.actors);
  rc.capacity = static_cast<uint64_t>(c.replay_capacity);
  rc.height = rc.width = static_cast<uint32_t>(c.image_size);
  rc.frame_stack = c.pixels() ? static_cast<uint32_t>(c.frame_stack) : 1;
  rc.action_dim = static_cast<uint32_t>(A);
  rc.state_dim = c.pixels() ? 0 : static_cast<uint32_t>(obs_dim);
  rc.positions = c.pixels() ? static_cast<uint32_t>(coverage_spec(c.task).qpos_size) : 0;
  rc.checksums = c.replay_checksums;
  check_shm_space(ipc::Replay::bytes_for(rc));
  ipc::ControlConfig cc;
  cc.run_id = seg.run_id, cc.config_hash = hash;
  // Over N ranks every node collects 1/N of the run's agent steps (init_steps and the length too) while its learner
  // does every update of the run: its limiter's ratio is the run's × N, and its init burst the run's init_steps.
  const uint64_t N = static_cast<uint64_t>(ranks);
  cc.limiter.ratio = c.replay_ratio * static_cast<double>(N);
  cc.limiter.init_steps = (static_cast<uint64_t>(c.init_steps) + N - 1) / N;
  cc.limiter.burst_updates = static_cast<uint64_t>(c.init_steps);
  cc.limiter.slack = static_cast<uint64_t>(c.replay_slack);
  cc.action_repeat = static_cast<uint64_t>(c.action_repeat);
  // Rounded up to whole agent steps, as rcac-train runs (801 env steps at action repeat 8: 101 agent steps, 808 env
  // steps), so that the run ends with an evaluation at or past num_env_steps.
  const uint64_t run_agent_steps = static_cast<uint64_t>((c.num_env_steps + c.action_repeat - 1) / c.action_repeat);
  cc.target_agent_steps = (run_agent_steps + N - 1) / N;
  cc.rank = static_cast<uint64_t>(rank), cc.ranks = N;
  cc.task = c.task, cc.mode = c.mode, cc.run_dir = fs::absolute(dir).string();
  // Resumed: the fresh schedule from the checkpoint's counters on (the rest of an init burst a stop cut short
  // included), after a refill when the replay's contents did not come back.
  if (resume) cc.limiter = ipc::resumed_schedule(cc.limiter, rs.agent_steps, rs.updates, !rs.replay.empty());
  // The replay first, restored, then the control segment: inspectors (and tests) find a run by its control
  // segment, and must never see a resumed run's replay before its contents are back.
  seg.replay = std::make_unique<ipc::Replay>(ipc::Replay::create(rc));
  if (!rs.replay.empty()) seg.replay->copy_in(rs.replay);
  seg.control = std::make_unique<ipc::Control>(ipc::Control::create(cc));
  if (!rs.replay.empty()) {
    con.say(spdlog::level::info, "replay restored from the checkpoint");
  } else if (resume) {
    con.say(spdlog::level::warn, "the actors refill the replay with " + std::to_string(cc.limiter.init_steps) +
                                     " agent steps of the current policy before updates resume");
  }
  rs.replay.clear(), rs.replay.shrink_to_fit();
  const Policy probe(c, obs_dim, A);
  // The first publication (the run's starting weights) stays readable: the evaluation at a fresh run's 0 env steps
  // takes it even when the learner has published others by the time the evaluator is up.
  seg.weights = std::make_unique<ipc::WeightBoard>(
      ipc::WeightBoard::create({seg.run_id, hash, probe.floats(), ipc::kRunWeightBuffers, ipc::SegmentKind::kWeights, true}));
  if (c.pixels())
    seg.gallery = std::make_unique<ipc::WeightBoard>(ipc::WeightBoard::create(
        {seg.run_id, hash, ipc::gallery_floats(static_cast<int>(c.image_size), static_cast<int>(c.image_size)), 2,
         ipc::SegmentKind::kGallery}));
}

// rcac-learner's command line (the agreement's pipes, over several ranks resumed, added by the caller).
std::vector<std::string> learner_argv(const std::string& bin, const std::string& dir, const std::string& run_id,
                                      bool resume, int64_t resume_at) {
  std::vector<std::string> argv = {bin + "/rcac-learner", "--run-dir", dir, "--run-id", run_id, "--quiet"};
  if (resume) argv.push_back("--resume");
  if (resume && resume_at >= 0) argv.insert(argv.end(), {"--resume-at", std::to_string(resume_at)});
  return argv;
}

// 3–5. The run's children from spawn to stop: starts them, then supervises (reaps, restarts actors with back-off,
// notices the end, the time limit and signals, shows the status line) until every child has ended, through one
// stop path (begin_stop) whatever the reason. Never leaves a child running: past a 600 s stop deadline it kills.
class Supervisor {
 public:
  Supervisor(const LaunchOptions& o, const std::string& run_id, const std::string& bin, RunSegments& seg,
             Console& con, spdlog::logger& log, const std::string& resumed_from, int64_t resume_at = -1)
      : o_(o), c_(o.config), dir_(o.run_dir), run_id_(run_id), bin_(bin), control_(*seg.control),
        cb_(seg.control->block()), con_(con), log_(log), limiter_(cb_), target_(cb_.target_agent_steps * cb_.ranks) {
    cb_.launcher_pid.store(::getpid(), std::memory_order_relaxed);
    my_slot_ = control_.claim_slot(ipc::Role::kLauncher, ::getpid());
    cb_.procs[my_slot_].status.store(static_cast<uint32_t>(ipc::ProcStatus::kRunning), std::memory_order_relaxed);
    cb_.run_state.store(static_cast<uint32_t>(ipc::RunState::kCollecting), std::memory_order_release);
    // The learner first (it publishes the initial weights), then the actors and the evaluator.
    children_.push_back({"learner", ipc::Role::kLearner});
    for (int l = 0; l < c_.actors; ++l) children_.push_back({"actor-" + std::to_string(l), ipc::Role::kActor, l});
    if (o_.eval) children_.push_back({"evaluator", ipc::Role::kEvaluator});
    resumed_from_ = resumed_from;
    resume_at_ = resume_at;
  }

  // 3. Spawn every child and say where their logs are.
  void spawn_all(pid_t learner = 0) {
    for (auto& ch : children_) {
      if (ch.role == ipc::Role::kLearner && learner > 0) {  // started already (the ranks' resume agreement)
        ch.pid = learner, ch.running = true, ch.restart_at = -1;
        log_.info("started {} (pid {}) before the segments, to agree on the resume point", ch.name, ch.pid);
        continue;
      }
      start(ch);
    }
    std::string logs = dir_ + "/launch.log";
    for (const auto& ch : children_) logs += ", " + dir_ + "/" + ch.name + ".log";
    con_.say(spdlog::level::info, "run " + run_id_ + " (" + c_.task + ", " + c_.mode + ", " +
                                      std::to_string(c_.actors) + " actors" +
                                      (cb_.ranks > 1 ? " on each of " + std::to_string(cb_.ranks) + " ranks" : "") +
                                      (o_.resume ? ", resumed from " + resumed_from_ : "") + ") in " + dir_);
    con_.say(spdlog::level::info, "logs: " + logs + " (each process's own output: <name>.out)");
    con_.say(spdlog::level::info, "watch it with: rcac-inspect " + run_id_);
  }

  // 4. Supervise until every child has ended; returns the run's exit status.
  int supervise() {
    t0_ = now_s();
    rate_window_.push_back({t0_, cb_.agent_steps.load(), cb_.updates.load()});
    for (;;) {
      try {
        const double now = now_s();
        // The signal first: Ctrl-C in a terminal reaches every child of the process group too, and a child that
        // ends because of it must be seen as stopping, not as dying (no restart, no "the learner exited").
        if (const int sig = g_signal.load(); sig && !stopping_)
          begin_stop(std::string("stopped by SIG") + (sigabbrev_np(sig) ? sigabbrev_np(sig) : "?"), 0,
                     spdlog::level::info);
        reap(now);
        if (!stopping_) {
          restart_due(now);
          check_end(now);
        }
        bool any_running = false;
        for (const auto& ch : children_) any_running |= ch.running;
        if (stopping_ && !any_running) break;
        enforce_deadline(now);
        control_.heartbeat(my_slot_);
        if (now - last_status_ >= 1.0) status_line(now);
      } catch (const std::exception& e) {  // never leave the children running: stop them through the one exit path
        begin_stop(std::string("launcher error: ") + e.what(), 1, spdlog::level::err);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    con_.close_status();
    return exit_code_;
  }

  // 5. Stopped: the final run state, the launcher's slot released and the summary line.
  void report_end() {
    const auto ckpts = learner::list_checkpoints(dir_);
    const auto evals = control_.evals();
    cb_.run_state.store(static_cast<uint32_t>(exit_code_ ? ipc::RunState::kFailed : ipc::RunState::kStopped),
                        std::memory_order_release);
    control_.release_slot(my_slot_, exit_code_ ? ipc::ProcStatus::kFailed : ipc::ProcStatus::kStopped);
    con_.say(exit_code_ ? spdlog::level::err : spdlog::level::info,
             fmt::format("{}: {} env steps, {} updates{}{}; segments removed", exit_code_ ? "run failed" : "run stopped",
                         with_commas(control_.run_agent_steps() * c_.action_repeat), with_commas(cb_.updates.load()),
                         evals.empty() ? "" : fmt::format(", last evaluation {:.1f}", evals.back().mean),
                         ckpts.empty() ? "" : ", checkpoint " + ckpts.front()));
    // Short of the run's end with a checkpoint: the command that continues it (the same over several ranks).
    if (!ckpts.empty() && control_.run_agent_steps() < target_)
      con_.say(spdlog::level::info, "continue the run with: " + resume_command());
  }

 private:
  void start(Child& ch) {
    std::vector<std::string> argv;
    if (ch.role == ipc::Role::kLearner) {
      argv = learner_argv(bin_, dir_, run_id_, o_.resume, resume_at_);
    } else if (ch.role == ipc::Role::kActor) {
      argv = {bin_ + "/rcac-actor", "--run-dir", dir_, "--run-id", run_id_, "--lane", std::to_string(ch.lane),
              "--restart", std::to_string(ch.restarts), "--rank", std::to_string(cb_.rank)};
    } else {
      argv = {bin_ + "/rcac-actor", "--run-dir", dir_, "--run-id", run_id_, "--eval"};
    }
    ch.pid = spawn(argv, dir_ + "/" + ch.name + ".out");
    ch.running = true, ch.restart_at = -1;
    log_.info("started {} (pid {})", ch.name, ch.pid);
  }

  // How the user continues this run: over several ranks, under mpirun from the run's directory (rank 0's).
  std::string resume_command() const {
    const std::string dir = fs::absolute(dir_).lexically_normal().string();
    if (cb_.ranks <= 1) return "rcac-launch --resume " + shell_quoted(dir);
    const std::string run_dir = cb_.rank > 0 ? fs::path(dir).parent_path().string() : dir;
    return "mpirun -np " + std::to_string(cb_.ranks) + " rcac-launch --resume " + shell_quoted(run_dir);
  }

  // The one stop path: every child is asked to stop through the control block; a failure code sticks.
  void begin_stop(const std::string& why, int code, spdlog::level::level_enum lvl) {
    if (stopping_) return;
    stopping_ = true;
    if (code) exit_code_ = code;
    con_.say(lvl, why + " — stopping every process");
    cb_.run_state.store(static_cast<uint32_t>(code ? ipc::RunState::kFailed : ipc::RunState::kStopping),
                        std::memory_order_release);
    control_.request_stop();
    stop_deadline_ = now_s() + 600;
  }

  void release_slot_of(pid_t pid, bool ok) {
    for (int i = 0; i < ipc::kMaxProcesses; ++i)
      if (cb_.procs[i].pid.load(std::memory_order_acquire) == pid)
        control_.release_slot(i, ok ? ipc::ProcStatus::kStopped : ipc::ProcStatus::kFailed);
  }

  // Children that ended: the learner's end stops the run (a failure unless it was asked to stop and exited 0);
  // an actor's end while running is restarted after a back-off, up to actor_restarts times.
  void reap(double now) {
    for (Exit e = reap_any(); e.pid != 0; e = reap_any()) {
      Child* ch = nullptr;
      for (auto& x : children_)
        if (x.pid == e.pid && x.running) ch = &x;
      if (!ch) continue;
      ch->running = false;
      release_slot_of(e.pid, e.status == 0);
      log_.info("{} (pid {}) ended: {}", ch->name, e.pid, describe(e));
      if (ch->role == ipc::Role::kLearner) {
        ch->done = true;
        if (e.status == 3) {
          begin_stop("the learner stopped on a non-finite loss (see " + dir_ +
                         "/learner.log); the last good checkpoint is kept", 3, spdlog::level::err);
          exit_code_ = 3;
        } else if (!stopping_ && e.status == 0 && cb_.ranks > 1) {
          // The ranks' learners leave their loop together: another rank's launcher asked (its time limit, the
          // end of its share, a signal), and this rank's learner checkpointed and ended with it.
          begin_stop(control_.run_agent_steps() >= target_ ? "rank 0 ended the run at its end"
                                                            : "the run was stopped on another rank",
                     0, spdlog::level::info);
        } else if (!stopping_ || e.status != 0) {
          const bool resumable = !learner::list_checkpoints(dir_).empty();
          begin_stop("the learner " + describe(e) + " (see " + dir_ + "/learner.log and learner.out)" +
                         (resumable ? "; continue the run with: " + resume_command() : ""),
                     1, spdlog::level::err);
          exit_code_ = exit_code_ ? exit_code_ : 1;
        }
        continue;
      }
      const bool finished = e.status == 0 && target_ > 0 && control_.run_agent_steps() >= target_;
      if (stopping_ || finished || (ch->role == ipc::Role::kEvaluator && e.status == 0)) {
        ch->done = true;
        continue;
      }
      if (ch->restarts >= c_.actor_restarts) {
        ch->done = true;
        begin_stop(ch->name + " " + describe(e) + " and was restarted " + std::to_string(ch->restarts) +
                       " times already (actor_restarts)", 1, spdlog::level::err);
        continue;
      }
      ++ch->restarts;
      const double backoff = std::min(10.0, 0.5 * std::pow(2.0, ch->restarts - 1));
      ch->restart_at = now + backoff;
      con_.say(spdlog::level::warn, ch->name + " " + describe(e) + " (see " + dir_ + "/" + ch->name +
                                        ".log); restarting it in " + fmt::format("{:.1f}", backoff) +
                                        " s (restart " + std::to_string(ch->restarts) + " of " +
                                        std::to_string(c_.actor_restarts) + ")");
    }
  }

  void restart_due(double now) {
    for (auto& ch : children_)
      if (!ch.running && !ch.done && ch.restart_at >= 0 && now >= ch.restart_at) start(ch);
  }

  // The run's own ends: every actor finished its share of env steps, or the --seconds limit.
  void check_end(double now) {
    bool all_done = true;
    for (const auto& ch : children_)
      if (ch.role != ipc::Role::kLearner && !ch.done) all_done = false;
    // Over several ranks only rank 0 (the one with the evaluator) ends the run at its end: another rank whose actors
    // are done keeps its learner in the ranks' updates until rank 0's final evaluation is written and rank 0 stops
    // the learners together ("stopped on another rank" below). Before, such a rank stopped as soon as its actors
    // ended, the learners with it, and rank 0's evaluator dropped the row it was running.
    if (all_done && cb_.ranks > 1 && cb_.rank != 0) all_done = false;
    if (all_done)
      begin_stop("the run reached " + with_commas(target_ * c_.action_repeat) + " env steps", 0, spdlog::level::info);
    if (o_.seconds > 0 && now - t0_ >= o_.seconds)
      begin_stop("the time limit of " + fmt::format("{:.0f}", o_.seconds) + " s is reached", 0, spdlog::level::info);
  }

  void enforce_deadline(double now) {
    if (!stopping_ || now <= stop_deadline_ || killed_) return;
    for (const auto& ch : children_)
      if (ch.running) {
        con_.say(spdlog::level::err, ch.name + " did not stop within 600 s: killing it");
        kill(ch.pid, SIGKILL);
      }
    killed_ = true;
    exit_code_ = exit_code_ ? exit_code_ : 1;
  }

  // env steps, rates, policy lag, the last evaluation and the ETA: the slower of the actors (steps left) and the
  // learner (updates the ratio still asks for).
  void status_line(double now) {
    const uint64_t steps = control_.run_agent_steps(), updates = cb_.updates.load();
    // Rates over the last kRateWindow seconds (sampled every 2 s): at about one update per second a 2-s window
    // holds one or two updates, and its rate (and the ETA) jumped between 0.5, 1.0 and 1.5 updates/s.
    if (now - rate_window_.back().t >= 2.0) {
      rate_window_.push_back({now, steps, updates});
      while (rate_window_.size() > 2 && now - rate_window_[1].t >= kRateWindow) rate_window_.pop_front();
      const RateSample& first = rate_window_.front();
      const double dt = now - first.t;
      steps_rate_ = static_cast<double>(steps - first.steps) / dt;
      upd_rate_ = static_cast<double>(updates - first.updates) / dt;
    }
    const uint64_t published = cb_.learner.published_version.load();
    uint64_t oldest = published;
    for (const auto& p : cb_.procs)
      if (p.pid.load() != 0 && p.role.load() == static_cast<uint32_t>(ipc::Role::kActor) && p.weight_version.load() > 0)
        oldest = std::min<uint64_t>(oldest, p.weight_version.load());
    std::string line = fmt::format("[{}] env steps {}/{} | {:.1f} agent steps/s | {:.2f} updates/s | policy lag {} | ",
                                   ipc::to_string(static_cast<ipc::RunState>(cb_.run_state.load())),
                                   with_commas(steps * c_.action_repeat), with_commas(target_ * c_.action_repeat),
                                   steps_rate_, upd_rate_, (published - oldest) * c_.publish_every);
    const auto evals = control_.evals();
    line += evals.empty() ? "no evaluation yet"
                          : fmt::format("eval {:.1f} @ {}", evals.back().mean, with_commas(evals.back().env_steps));
    // Inside the warm-up and the init burst the actors wait by design (no agent steps/s): say where the schedule
    // is, with the phase's own ETA; the run's ETA means something only once the ratio holds.
    const ipc::SchedulePhase ph = ipc::schedule_phase(cb_, cb_.agent_steps.load(), updates);
    if (ph.kind != ipc::SchedulePhase::kRatio) {
      const double rate = ph.kind == ipc::SchedulePhase::kBurst ? upd_rate_ : steps_rate_ / std::max<uint64_t>(1, cb_.ranks);
      const std::string unit = ph.kind == ipc::SchedulePhase::kBurst ? "" : " agent steps";
      line += fmt::format(" | {} {}/{}{}", ipc::phase_name(ph), with_commas(ph.done), with_commas(ph.total), unit);
      line += rate > 0 ? " (ETA " + fmt_duration(static_cast<double>(ph.total - std::min(ph.done, ph.total)) / rate) + ")"
                       : " (ETA ?)";
      line += " | the run's ETA once the ratio holds";
    } else if (target_ > steps) {
      double eta = steps_rate_ > 0 ? static_cast<double>(target_ - steps) / steps_rate_ : -1;
      if (c_.replay_ratio > 0) {
        const uint64_t need = limiter_.allowed_updates(target_ / cb_.ranks);
        eta = need <= updates ? eta
              : upd_rate_ > 0 ? std::max(eta, static_cast<double>(need - updates) / upd_rate_)
                              : -1;
      }
      line += " | ETA " + fmt_duration(eta);
    }
    if (stopping_) line += " | stopping";
    con_.status(line, now);
    last_status_ = now;
  }

  const LaunchOptions& o_;
  const TrainConfig& c_;
  const std::string dir_, run_id_, bin_;
  ipc::Control& control_;
  ipc::ControlBlock& cb_;
  Console& con_;
  spdlog::logger& log_;
  ipc::ReplayRatioLimiter limiter_;  // read-only use: the schedule, for the ETA
  const uint64_t target_;
  std::string resumed_from_;
  int64_t resume_at_ = -1;
  std::vector<Child> children_;
  int my_slot_ = -1, exit_code_ = 0;
  bool stopping_ = false, killed_ = false;
  double t0_ = 0, stop_deadline_ = 0, last_status_ = 0, steps_rate_ = 0, upd_rate_ = 0;
  struct RateSample {
    double t;
    uint64_t steps, updates;
  };
  static constexpr double kRateWindow = 30.0;  // seconds
  std::deque<RateSample> rate_window_;
};

}  // namespace

int run_launch(const LaunchOptions& opts) {
  // A node of a run over several ranks works in its own directory (rank 0: the run's) on its own segments.
  LaunchOptions o = opts;
  const int N = std::max(1, opts.ranks), rank = N > 1 ? opts.rank : 0;
  if (N > 1) {
    if (rank > 0) o.run_dir = opts.run_dir + "/rank-" + std::to_string(rank);
    o.eval = opts.eval && rank == 0;
  }
  const TrainConfig& c = o.config;
  const std::string& dir = o.run_dir;
  const std::string who = N > 1 ? "rcac-launch (rank " + std::to_string(rank) + "): " : "rcac-launch: ";
  if (c.batch_size % N != 0) {
    std::fprintf(stderr, "%skey 'batch_size': %lld does not split over %d ranks; use a multiple of %d\n", who.c_str(),
                 static_cast<long long>(c.batch_size), N, N);
    return 2;
  }
  // One run per folder: the folder's lock, taken before anything of it is read and inherited by every process this
  // launcher starts (the learner writes its final checkpoint even after a killed launcher), so the folder is held
  // until the last of them has ended. A second rcac-launch or rcac-train on it, on this host or another sharing it,
  // is refused naming the holder.
  fs::create_directories(dir);
  std::unique_ptr<RunFolderLock> folder_lock;
  try {
    folder_lock = std::make_unique<RunFolderLock>(dir, "rcac-launch", 2000, true);
  } catch (const RunFolderBusy& e) {
    std::fprintf(stderr, "%s%s is in use by %s: one process runs a run folder at a time; stop that one first "
                 "(SIGINT), or wait for it\n", who.c_str(), dir.c_str(), e.what());
    return 2;
  } catch (const RunFolderLockError& e) {
    std::fprintf(stderr, "%s%s\n", who.c_str(), e.what());
    return 2;
  }
  if (!folder_lock->node_local_warning().empty())
    std::fprintf(stderr, "%swarning: %s\n", who.c_str(), folder_lock->node_local_warning().c_str());
  if (!o.resume && fs::exists(dir + "/config.yaml")) {
    std::fprintf(stderr, "%s%s already holds a run; continue it with --resume %s or choose another --run-dir\n",
                 who.c_str(), dir.c_str(), opts.run_dir.c_str());
    return 2;
  }
  const std::string run_id = node_run_id(opts.run_dir, rank, N);
  // mpirun ends an aborted job by SIGKILLing every rank's process group: the guard removes this node's segments
  // then. Started first, while this process has no threads.
  if (N > 1 && !start_segment_guard(run_id))
    std::fprintf(stderr, "%scould not start the segment guard: a killed rank leaves its segments\n", who.c_str());
  fs::create_directories(dir);
  auto log = make_logger("launch", dir + "/launch.log", false);
  Console con(!o.quiet, *log, rank);
  // Under mpirun's default binding (one core per rank for np ≤ 2, a socket above; --map-by keeps it) every child
  // would share this process's mask: the node's learner, actors and evaluator get every CPU of the node's cpuset
  // instead — for mpirun -np 1 too. A binding the user asked for (--bind-to, --cpu-bind) is kept.
  if (N > 1 || o.mpi_task)
    if (const std::string changed = reset_affinity_to_cgroup(); !changed.empty())
      log->info("the CPU binding mpirun gave this rank is widened to the node's cpuset for its processes: {}", changed);
  const std::string bin = o.bin_dir.empty() ? own_bin_dir() : o.bin_dir;
  if (const int refused = check_launch(o, run_id, bin, con)) return refused;

  // Sizes of the task, and where a resumed run starts.
  int A = 0, obs_dim = 0;
  {
    Environment probe(c.task, 0);
    A = probe.action_size(), obs_dim = probe.observation_size();
  }
  ResumeState rs;
  std::unique_ptr<EarlyLearner> early;  // over several ranks resumed: the learner that agrees on the update
  try {
    if (o.resume) {
      int64_t common = -1;
      if (N > 1) {
        // The node's learner agrees on the update with the other ranks' before the segments exist.
        early = std::make_unique<EarlyLearner>(learner_argv(bin, dir, run_id, true, -1), dir + "/learner.out");
        try {
          common = early->agreed_update();
        } catch (const ConfigError&) {
          // No update every rank holds: where this rank's own checkpoint names another rank count (a resume over
          // more ranks than the run had), that is the refusal to give; read only on this failure.
          try {
            (void)read_resume_state(c, dir, N, -1, [](const std::string&) {});
          } catch (const ConfigError&) {
            throw;
          } catch (const std::exception&) {  // none of its own either: the agreement's message says so
          }
          throw;
        }
      }
      rs = read_resume_state(c, dir, N, common, [&](const std::string& m) { con.say(spdlog::level::warn, m); });
      if (common >= 0 && common != learner::checkpoint_update(learner::list_checkpoints(dir).front())) {
        const int aside = learner::set_aside_newer_checkpoints(dir, common);
        con.say(spdlog::level::warn, "resuming from update " + std::to_string(common) +
                                         ", the newest checkpoint every rank holds (a rank stopped before writing "
                                         "its last; " + std::to_string(aside) + " newer set aside as *.abandoned); "
                                         "the replay refills where its file is not beside it");
      }
      truncate_csv(dir + "/eval.csv", 0, static_cast<int64_t>(rs.agent_steps) * N * c.action_repeat);
    }
    write_text(dir + "/config.yaml", to_yaml(c));
  } catch (const EarlyLearner::LearnerGone& e) {
    con.say(spdlog::level::err, e.what());
    return 1;
  } catch (const std::exception& e) {
    con.say(spdlog::level::err, e.what());
    return 2;
  }

  RunSegments seg;  // removed however the launcher ends (short of SIGKILL: then by the guard, over MPI)
  seg.run_id = run_id;
  try {
    create_segments(seg, c, dir, o.resume, rs, A, obs_dim, rank, N, con);
  } catch (const ConfigError& e) {
    con.say(spdlog::level::err, e.what());
    return 2;
  } catch (const ipc::SegmentError& e) {
    con.say(spdlog::level::err, std::string("cannot create the run's segments: ") + e.what());
    return 2;
  }
  pid_t agreed_learner = 0;  // over several ranks resumed: started once every rank's launcher said "go"
  if (early) {
    try {
      agreed_learner = early->go();
    } catch (const EarlyLearner::LearnerGone& e) {
      con.say(spdlog::level::err, e.what());
      return 1;
    } catch (const ConfigError& e) {
      con.say(spdlog::level::err, e.what());
      return 2;
    }
  }
  Supervisor run(o, run_id, bin, seg, con, *log, rs.path, rs.at_most);
  run.spawn_all(agreed_learner);
  const int status = run.supervise();
  run.report_end();
  return status;
}

}  // namespace rcac::tools
