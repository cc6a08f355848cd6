// actor_loop.cpp — the actor's and the evaluator's loops over the run's segments. SIGINT/SIGTERM only set a flag;
// both loops end through one path that releases the process slot. A killed actor leaves at most one torn slot in
// its lane (never read; the restarted writer continues after the last committed one).
#include "actor/actor_loop.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <thread>

#include "actor/evaluate.h"
#include "actor/pixel_env.h"
#include "common/eval_csv.h"
#include "common/logging.h"
#include "common/stop_signals.h"
#include "common/nn/parallel.h"
#include "common/numpy_random.h"
#include "common/png_image.h"
#include "common/policy.h"
#include "ipc/control.h"
#include "ipc/limiter.h"
#include "ipc/replay.h"
#include "ipc/weight_board.h"

namespace rcac {

namespace fs = std::filesystem;

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }

void install_handlers() { install_stop_signals(on_signal); }

uint64_t splitmix(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// Everything a process of the run attaches to, checked against the task it is about to run.
struct RunSegments {
  ipc::Control control;
  ipc::WeightBoard board;
};

RunSegments attach_run(const TrainConfig& c, const std::string& run_id, int obs_dim, int action_dim) {
  ipc::ControlConfig cc;
  cc.run_id = run_id;
  cc.config_hash = config_hash(c);
  ipc::Control control = ipc::Control::attach(cc, ipc::Access::kReadWrite);
  const Policy probe(c, obs_dim, action_dim);
  ipc::WeightBoard board = ipc::WeightBoard::attach({run_id, cc.config_hash, probe.floats(), ipc::kRunWeightBuffers}, ipc::Access::kReadOnly);
  return {std::move(control), std::move(board)};
}

struct SlotGuard {
  ipc::Control& control;
  int slot;
  ipc::ProcStatus final_status = ipc::ProcStatus::kStopped;
  ~SlotGuard() {
    if (slot >= 0) control.release_slot(slot, final_status);
  }
};

// Frames per second over windows of about two seconds (tick(0) while waiting, so a waiting actor reads 0).
struct RateMeter {
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  uint64_t n = 0;
  bool tick(uint64_t frames, double* rate) {
    n += frames;
    const auto now = std::chrono::steady_clock::now();
    const double dt = std::chrono::duration<double>(now - t0).count();
    if (dt < 2.0) return false;
    *rate = static_cast<double>(n) / dt;
    n = 0, t0 = now;
    return true;
  }
};

bool have_ffmpeg() { return std::system("command -v ffmpeg >/dev/null 2>&1") == 0; }

// The exit statuses of both loops: 4 when the run's segments are missing or do not match, 1 for other errors.
template <class Body>
int guarded(spdlog::logger& log, const std::string& run_id, Body body) {
  try {
    return body();
  } catch (const ipc::SegmentError& e) {
    log.error("cannot attach to run {}: {}", run_id, e.what());
    return 4;
  } catch (const std::exception& e) {
    log.error("{}", e.what());
    return 1;
  }
}
}  // namespace

uint32_t actor_seed(const TrainConfig& c, int lane, int restart, int rank) {
  // Rank 0 adds nothing: a one-node run's seeds are unchanged.
  const uint64_t by_rank = rank > 0 ? splitmix(static_cast<uint64_t>(rank) * 0xD1B54A32D192ED03ull) : 0;
  const uint64_t h = splitmix(splitmix(static_cast<uint64_t>(c.seed)) ^ (static_cast<uint64_t>(lane) << 32) ^
                              static_cast<uint64_t>(restart) * 0x632BE59BD9B4E019ull ^ by_rank);
  uint32_t s = static_cast<uint32_t>(h & 0x7FFFFFFF);
  if (s >= static_cast<uint64_t>(c.seed) + 1000 && s < static_cast<uint64_t>(c.seed) + 1000 + c.eval_episodes) s += 100000;
  return s;
}

int run_actor_process(const ActorProcessOptions& o) {
  const TrainConfig& c = o.config;
  const std::string name = "actor-" + std::to_string(o.lane);
  auto log = make_logger(name, o.run_dir + "/" + name + ".log", false);
  install_handlers();
  nn::set_threads(1);  // batch-1 inference: one thread per actor, the cores belong to the learner
  return guarded(*log, o.run_id, [&] {
    const uint32_t seed = actor_seed(c, o.lane, o.restart, o.rank);
    PixelEnv env(c.task, seed, env_options(c));
    const int A = env.env().action_size(), obs_dim = env.env().observation_size();
    RunSegments run = attach_run(c, o.run_id, obs_dim, A);
    ipc::Replay replay = ipc::Replay::attach_any(o.run_id, config_hash(c), ipc::Access::kReadWrite);
    const ipc::ReplayHeader& rh = replay.header();
    if (rh.action_dim != static_cast<uint32_t>(A) || rh.state_dim != (c.pixels() ? 0u : static_cast<uint32_t>(obs_dim)))
      throw std::runtime_error("the replay segment was made for another task (action size " + std::to_string(rh.action_dim) + ")");
    if (rh.positions != (c.pixels() ? static_cast<uint32_t>(env.env().model()->nq) : 0u))
      throw std::runtime_error("the replay segment keeps " + std::to_string(rh.positions) + " positions per slot, " +
                               c.task + " has " + std::to_string(env.env().model()->nq));
    if (o.lane < 0 || static_cast<uint32_t>(o.lane) >= rh.lanes)
      throw std::runtime_error("lane " + std::to_string(o.lane) + " does not exist (the replay has " +
                               std::to_string(rh.lanes) + ")");
    ipc::Control& control = run.control;
    ipc::ControlBlock& cb = control.block();
    if (cb.rank != static_cast<uint64_t>(o.rank))
      throw std::runtime_error("this actor was started as rank " + std::to_string(o.rank) + "'s, the run's control block is rank " +
                               std::to_string(cb.rank) + "'s");
    SlotGuard guard{control, control.claim_slot(ipc::Role::kActor, ::getpid())};
    if (guard.slot < 0) throw std::runtime_error("no free process slot in the control block");
    ipc::ProcessSlot& me = cb.procs[guard.slot];
    me.lane.store(static_cast<uint32_t>(o.lane), std::memory_order_relaxed);
    me.seed.store(seed, std::memory_order_relaxed);
    me.restarts.store(static_cast<uint32_t>(o.restart), std::memory_order_relaxed);
    log->info("{} (lane {}, restart {}{}) of run {}: task {}, env seed {}", name, o.lane, o.restart,
              cb.ranks > 1 ? ", rank " + std::to_string(o.rank) : std::string(), o.run_id, c.task, seed);

    Policy policy(c, obs_dim, A);
    ipc::WeightSnapshot snapshot(run.board);
    ipc::LaneWriter writer(replay, static_cast<uint32_t>(o.lane));
    ipc::ReplayRatioLimiter limiter(cb);
    NumpyRandomState rng(seed ^ 0xAC7AC7ACu);
    std::vector<float> action_f(A), eps(A);
    std::vector<double> action(A);
    std::vector<uint8_t> state_bytes;
    std::vector<float> positions;
    auto frame_now = [&] { return replay_payload(env, state_bytes); };
    auto positions_now = [&] { return replay_positions(env, positions); };
    ActionSource source = ActionSource::kRandom;
    uint64_t steps = 0, episodes = 0, curious_steps = 0, policy_steps = 0;
    double ep_return = 0, rate = 0;
    bool at_boundary = true;
    RateMeter meter;
    me.status.store(static_cast<uint32_t>(ipc::ProcStatus::kRunning), std::memory_order_relaxed);
    const char* why = "stop requested";
    while (!g_stop.load(std::memory_order_relaxed) && !control.stop_requested()) {
      control.heartbeat(guard.slot);
      if (cb.target_agent_steps > 0 && cb.agent_steps.load(std::memory_order_acquire) >= cb.target_agent_steps) {
        why = "the run's length is reached";
        break;
      }
      if (at_boundary) {
        env.reset();
        writer.append(frame_now(), nullptr, 0.0f, true, positions_now());
        ep_return = 0, at_boundary = false;
      }
      auto refresh = [&] {
        if (snapshot.refresh()) {
          policy.load(snapshot.weights());
          me.weight_version.store(snapshot.version(), std::memory_order_relaxed);
        }
      };
      if (!limiter.wait_for_step(200000)) {  // waits on the learner; re-checks the stop request
        me.status.store(static_cast<uint32_t>(ipc::ProcStatus::kWaiting), std::memory_order_relaxed);
        if (meter.tick(0, &rate)) me.rate.store(rate, std::memory_order_relaxed);
        if (cb.agent_steps.load(std::memory_order_acquire) >= cb.init_steps) refresh();  // keep up while waiting
        continue;
      }
      if (cb.agent_steps.load(std::memory_order_acquire) < cb.init_steps) {
        for (auto& a : action_f) a = static_cast<float>(rng.uniform(-1.0, 1.0));
        source = ActionSource::kRandom;
      } else {
        refresh();
        if (snapshot.version() == 0) {  // the learner has not published yet: wait for it
          std::this_thread::sleep_for(std::chrono::milliseconds(20));
          continue;
        }
        const bool curious = c.curious() && rng.random_sample() < c.p_curious;
        source = curious ? ActionSource::kCurious : ActionSource::kTask;
        for (auto& e : eps) e = static_cast<float>(rng.randn());
        policy.act(action_f.data(), env.stacked().data(), env.state().data(), curious, eps.data());
        ++policy_steps;
        curious_steps += curious;
        me.curious_share.store(static_cast<double>(curious_steps) / static_cast<double>(policy_steps),
                               std::memory_order_relaxed);
      }
      for (int i = 0; i < A; ++i) action[i] = action_f[i];
      const AgentStep s = env.step(action);
      writer.append(frame_now(), action_f.data(), static_cast<float>(s.reward), false, positions_now(), source);
      limiter.step_done();
      me.status.store(static_cast<uint32_t>(ipc::ProcStatus::kRunning), std::memory_order_relaxed);
      ep_return += s.reward;
      me.steps.store(++steps, std::memory_order_relaxed);
      if (meter.tick(1, &rate)) me.rate.store(rate, std::memory_order_relaxed);
      if (s.last) {
        me.episodes.store(++episodes, std::memory_order_relaxed);
        me.last_return.store(ep_return, std::memory_order_relaxed);
        log->info("episode {} | return {:.1f} | {} agent steps | {:.0f} frames/s | weights v{} | curious {:.2f}",
                  episodes, ep_return, steps, rate, snapshot.version(),
                  policy_steps ? static_cast<double>(curious_steps) / policy_steps : 0.0);
        at_boundary = true;
      }
    }
    log->info("{} stopping ({}): {} agent steps, {} episodes", name, why, steps, episodes);
    return 0;
  });
}

int run_evaluator_process(const EvaluatorProcessOptions& o) {
  const TrainConfig& c = o.config;
  auto log = make_logger("evaluator", o.run_dir + "/evaluator.log", false);
  install_handlers();
  nn::set_threads(1);
  return guarded(*log, o.run_id, [&] {
    Evaluator evaluator(c);
    const int A = evaluator.action_size(), obs_dim = evaluator.observation_size();
    RunSegments run = attach_run(c, o.run_id, obs_dim, A);
    ipc::Control& control = run.control;
    ipc::ControlBlock& cb = control.block();
    SlotGuard guard{control, control.claim_slot(ipc::Role::kEvaluator, ::getpid())};
    if (guard.slot < 0) throw std::runtime_error("no free process slot in the control block");
    ipc::ProcessSlot& me = cb.procs[guard.slot];
    Policy policy(c, obs_dim, A);
    ipc::WeightSnapshot snapshot(run.board);
    const std::string csv = o.run_dir + "/eval.csv";
    const int64_t last = last_csv_value(csv, 0, -1);
    int64_t last_eval = last;
    int64_t next_eval = last < 0 ? 0 : last + c.eval_every - last % c.eval_every;
    EvalCsv eval_csv(csv, static_cast<int>(c.eval_episodes));
    const int64_t R = c.action_repeat;
    // The run's env steps (over several ranks: this node's × ranks, tools/launch/launcher.h).
    const int64_t end_env_steps = static_cast<int64_t>(cb.target_agent_steps * std::max<uint64_t>(1, cb.ranks)) * R;
    const bool video = c.eval_video && c.pixels();
    const bool ffmpeg = video && have_ffmpeg();
    log->info("evaluator of run {}: {} episodes every {} env steps, next at {}{}", o.run_id, c.eval_episodes,
              c.eval_every, next_eval, video ? (ffmpeg ? ", videos (PNG + mp4)" : ", videos (PNG frames)") : "");
    if (video && !ffmpeg)
      log->warn("eval_video: true, but ffmpeg is not on the PATH: each evaluation video is kept as PNG frames only, "
                "no mp4 (tools/setup.sh installs ffmpeg)");
    me.status.store(static_cast<uint32_t>(ipc::ProcStatus::kWaiting), std::memory_order_relaxed);
    const ipc::ReplayRatioLimiter limiter(cb);  // read-only use: the updates the schedule allows at the end
    auto stop = [&] { return g_stop.load(std::memory_order_relaxed) || control.stop_requested(); };
    while (!stop()) {
      control.heartbeat(guard.slot);
      if (end_env_steps > 0 && last_eval >= end_env_steps) break;  // the final evaluation is done
      // Every eval_every env steps, and at the run's end whatever eval_every is: eval.csv's last row is the end.
      const int64_t due = end_env_steps > 0 ? std::min(next_eval, end_env_steps) : next_eval;
      // Due once the run has passed `due` and the learner has published weights made at or after it: the row is
      // stamped with the env steps and updates those weights were made at (ipc::WeightStamp), never with the moment
      // the evaluation ran (a fresh run's untrained weights are evaluated at 0, not after the warm-up).
      const int64_t agent_steps = static_cast<int64_t>(control.run_agent_steps());
      // The evaluation at 0 takes the run's first publication (the untrained weights, which the board keeps); the
      // others the newest.
      // The final one waits for the run's final weights: those of every update the schedule allows at the end.
      const bool first = due == 0 && snapshot.version() == 0;
      const bool final_due = end_env_steps > 0 && due == end_env_steps && cb.ratio > 0;
      if (agent_steps * R < due || (first ? snapshot.take_first() : snapshot.refresh(), snapshot.version() == 0) ||
          static_cast<int64_t>(snapshot.stamp().agent_steps) * R < due ||
          (final_due && snapshot.stamp().updates < limiter.allowed_updates(cb.target_agent_steps))) {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        continue;
      }
      const ipc::WeightStamp stamp = snapshot.stamp();
      policy.load(snapshot.weights());
      me.weight_version.store(snapshot.version(), std::memory_order_relaxed);
      me.status.store(static_cast<uint32_t>(ipc::ProcStatus::kRunning), std::memory_order_relaxed);
      EvalRow row;
      row.agent_steps = static_cast<int64_t>(stamp.agent_steps), row.env_steps = row.agent_steps * R;
      row.updates = static_cast<int64_t>(stamp.updates);
      std::string frames_dir;
      int frame_no = 0;
      Evaluator::FrameSink sink;
      if (video) {
        frames_dir = o.run_dir + "/video/eval-" + std::to_string(row.env_steps);
        fs::create_directories(frames_dir);
        sink = [&](std::span<const uint8_t> f) {
          char name[32];
          std::snprintf(name, sizeof name, "/frame-%05d.png", frame_no++);
          write_png_rgb(frames_dir + name, chw_to_hwc(f, evaluator.image_size(), evaluator.image_size()),
                        evaluator.image_size(), evaluator.image_size());
        };
      }
      const auto t0 = std::chrono::steady_clock::now();
      row.returns = evaluator.run(policy, [&] { control.heartbeat(guard.slot); return stop(); }, sink);
      if (static_cast<int64_t>(row.returns.size()) < c.eval_episodes) break;  // stopped mid-evaluation: no row
      eval_csv.add(row);
      ipc::EvalResult r;
      r.env_steps = static_cast<uint64_t>(row.env_steps);
      r.episodes = std::min<uint64_t>(row.returns.size(), ipc::kEvalEpisodes);
      r.mean = row.mean(), r.std = row.std(), r.min = row.min(), r.max = row.max();
      for (int k = 0; k < ipc::kEvalEpisodes && k < static_cast<int>(row.returns.size()); ++k) r.returns[k] = row.returns[k];
      control.push_eval(r);
      me.steps.fetch_add(1, std::memory_order_relaxed);
      me.last_return.store(r.mean, std::memory_order_relaxed);
      const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      log->info("eval at {} env steps (weights v{}, {} updates): mean {:.1f} std {:.1f} min {:.1f} max {:.1f} ({:.1f} s)",
                row.env_steps, snapshot.version(), row.updates, r.mean, r.std, r.min, r.max, secs);
      if (ffmpeg) {
        const std::string cmd = "ffmpeg -loglevel error -y -framerate 30 -i '" + frames_dir + "/frame-%05d.png' " +
                                "-pix_fmt yuv420p -vf 'scale=trunc(iw/2)*2:trunc(ih/2)*2' '" + frames_dir + ".mp4'";
        if (std::system(cmd.c_str()) != 0) log->warn("ffmpeg failed for {}", frames_dir);
      }
      last_eval = row.env_steps;
      while (next_eval <= row.env_steps) next_eval += c.eval_every;
      me.status.store(static_cast<uint32_t>(ipc::ProcStatus::kWaiting), std::memory_order_relaxed);
    }
    log->info("evaluator stopping");
    return 0;
  });
}

}  // namespace rcac
