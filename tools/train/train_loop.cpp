// train_loop.cpp — rcac-train's loop (SAC-AE train.py order: at an episode boundary log, checkpoint, evaluate,
// reset; then act, update, step, store). Periodic checkpoints are taken at episode boundaries; a stop checkpoints
// where it lands, mid-episode included (the simulation, the frame stack and an action chosen before a stop inside
// the init burst go with it), so a resumed run continues bit-identically either way. Never writes a checkpoint
// after a non-finite loss.
#include "tools/train/train_loop.h"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>

#include "actor/evaluate.h"
#include "actor/pixel_env.h"
#include "actor/probe_set.h"
#include "common/eval_csv.h"
#include "common/coverage.h"
#include "common/logging.h"
#include "common/stop_signals.h"
#include "common/nn/parallel.h"
#include "common/policy.h"
#include "ipc/control.h"
#include "ipc/replay.h"
#include "learner/checkpoint.h"
#include "learner/diagnostics.h"
#include "learner/finite_guard.h"
#include "learner/metrics.h"
#include "learner/rcac_update.h"
#include "learner/test_faults.h"
#include "tools/cli/format.h"
#include "tools/cli/run_files.h"

namespace rcac::train {

namespace fs = std::filesystem;
using learner::Blobs;
using tools::fmt_duration;
using tools::write_text;

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }

struct LoopState {
  int64_t agent_steps = 0, episode = 0, next_eval = 0, last_ckpt = 0;
  int64_t burst_left = -1;  // updates left of the init burst; −1 = not started
  bool at_boundary = true;
  char pad_[7] = {};  // explicit and zero: checkpoints store this struct's bytes (no indeterminate padding)
};
static_assert(sizeof(LoopState) == 6 * 8, "LoopState must have no implicit padding (checkpointed)");

// What a stop mid-episode keeps beside the simulation snapshot ("loop.episode"): the episode's return so far and
// whether the step's action was already chosen (a stop inside the init burst, between acting and stepping).
struct OpenEpisode {
  double ep_return = 0;
  int32_t action_pending = 0;
  int32_t source = 0;  // ActionSource of the pending action
};
static_assert(sizeof(OpenEpisode) == 16, "OpenEpisode must have no implicit padding (checkpointed)");

// Removes the process-private replay segment however the loop ends.
struct SegmentGuard {
  std::string run_id;
  ~SegmentGuard() { ipc::Segment::remove(run_id, ipc::SegmentKind::kReplay); }
};

// rcac-train's replay segments of processes that died without cleaning up (SIGKILL, power loss): removed.
void remove_stale_train_segments(spdlog::logger& log) {
  for (const auto& s : ipc::remove_stale_segments("train-"))
    log.warn("removed the stale replay segment of a crashed rcac-train ({}, pid {})", s.run_id, s.creator_pid);
}

}  // namespace

void install_stop_handlers() { install_stop_signals(on_signal); }

int run_training(const TrainOptions& opts) {
  TrainOptions o = opts;
  const TrainConfig& c = o.config;
  const int64_t N = o.ranks;
  const bool lead = o.rank == 0;
  if (o.rank > 0) o.run_dir += "/rank-" + std::to_string(o.rank), o.quiet = true;
  // A stop is agreed by every rank at the same point of the loop: one rank leaving alone would leave the others
  // inside a collective.
  auto stop_now = [&] { return N > 1 ? o.any_rank(g_stop.load()) : g_stop.load(); };
  const uint32_t seed = static_cast<uint32_t>(c.seed + 7919 * o.rank);
  fs::create_directories(o.run_dir);
  auto log = make_logger("train", o.run_dir + "/train.log", !o.quiet);
  nn::set_threads(static_cast<int>(c.threads));
  try {
    remove_stale_train_segments(*log);
    if (c.batch_size % N != 0 && o.exit_agreed) *o.exit_agreed = true;  // every rank sees the same config
    if (c.batch_size % N != 0)
      throw ConfigError("key 'batch_size': " + std::to_string(c.batch_size) + " does not split over " +
                        std::to_string(N) + " ranks; use a multiple of " + std::to_string(N));
    PixelEnv env(c.task, seed, env_options(c));
    const int A = env.env().action_size();
    const int obs_dim = env.env().observation_size();
    learner::RcacLearner learner(c, obs_dim, A, {o.rank, o.ranks, o.reducer});
    Policy policy(c, obs_dim, A);
    Evaluator evaluator(c);
    ipc::ReplayConfig rc;
    rc.run_id = "train-" + std::to_string(::getpid()) + "-" + std::to_string(ipc::monotonic_ns() % 1000000007ULL);
    rc.config_hash = config_hash(c);
    rc.lanes = 1;
    rc.capacity = static_cast<uint64_t>(c.replay_capacity);
    rc.height = rc.width = static_cast<uint32_t>(c.image_size);
    rc.frame_stack = c.pixels() ? static_cast<uint32_t>(c.frame_stack) : 1;
    rc.action_dim = static_cast<uint32_t>(A);
    rc.state_dim = c.pixels() ? 0 : static_cast<uint32_t>(obs_dim);
    rc.positions = c.pixels() ? static_cast<uint32_t>(coverage_spec(c.task).qpos_size) : 0;
    SegmentGuard guard{rc.run_id};
    ipc::Replay replay = ipc::Replay::create(rc);
    ipc::ReplaySampler sampler(replay, static_cast<uint64_t>(seed) * 0x9E3779B97F4A7C15ULL + 7);
    NumpyRandomState act_rng(seed ^ 0xAC7AC7ACu);
    LoopState st;
    learner::TrainCsv::Window csv_window;
    bool refilling = false;  // resumed without replay contents: no updates until init_steps transitions are back
    std::string open_episode;  // resumed mid-episode: the simulation snapshot to continue from
    OpenEpisode open{};
    std::vector<float> action_f(A), eps(A);
    learner::RcureWindow rcure_window;  // r_cure by source since the last diagnostics row
    int64_t evaluated_at = -1;            // the env steps of the newest evaluation (the final one is never repeated)

    if (o.resume) {
      // Over several ranks: the newest checkpoint every rank holds (a rank killed between two ranks' checkpoints
      // leaves them one apart), agreed before any rank loads one.
      int64_t common = -1;
      if (N > 1) {
        const std::vector<int64_t> mine = learner::intact_checkpoint_updates(o.run_dir);
        common = learner::common_checkpoint(mine, [&](int64_t v) { return -o.max_rank(-v); });
        if (common < 0) {
          if (o.exit_agreed) *o.exit_agreed = true;
          throw ConfigError("no checkpoint of the same update is intact on every rank (this rank holds " +
                            std::to_string(mine.size()) + "): the run cannot resume");
        }
        if (!mine.empty() && mine.front() != common)
          log->warn("resuming from update {}, the newest checkpoint every rank holds (this rank's newest is {}; "
                    "{} newer set aside as *.abandoned)",
                    common, mine.front(), learner::set_aside_newer_checkpoints(o.run_dir, common));
      }
      const learner::ResumePoint rp = learner::load_resume_point(o.run_dir, c, common);
      for (const auto& why : rp.skipped) log->warn("skipping checkpoint: {}", why);
      const Blobs& b = rp.blobs;
      learner.load(b);
      // The ranks resumed one learner: the same update (common above) and the same state, bit for bit. A rank whose
      // checkpoint holds another state (another run's folder, a file from an older build) would drift apart.
      if (o.group)
        if (const std::string differs = o.group->compare_value(learner.state_hash(), "the learner's state hash after "
                                                               "the resume");
            !differs.empty()) {
          if (o.exit_agreed) *o.exit_agreed = true;
          throw ConfigError(differs + ": the ranks' checkpoints of update " + std::to_string(learner.updates()) +
                            " are not one run's");
        }
      std::string why;
      const std::string saved_replay = learner::load_replay(rp, "loop.replay", &why);
      if (!saved_replay.empty())
        replay.copy_in(saved_replay);
      else
        log->warn("{}: the replay refills with the current policy ({} agent steps) before updates resume", why,
                  c.init_steps);
      refilling = saved_replay.empty();
      // Every rank continues an open episode, or none does (one rank refilling starts a new one): their episodes,
      // and the collectives at their ends, stay in step.
      if (N > 1) refilling = o.any_rank(refilling);
      sampler.set_rng_state(learner::get_blob(b, "loop.sampler_rng"));
      learner::get_rng(b, "loop.act_rng", act_rng);
      learner::get_rng(b, "loop.env_rng", env.env().random());
      st = learner::get_pod<LoopState>(b, "loop.state");
      csv_window = learner::get_pod<learner::TrainCsv::Window>(b, "loop.train_csv_window");
      if (b.count("loop.rcure_window.v3")) {
        rcure_window.totals() = learner::get_pod<learner::RcureBySource>(b, "loop.rcure_window.v3");
      } else if (b.count("loop.rcure_window.v2")) {
        const std::string& v2 = learner::get_blob(b, "loop.rcure_window.v2");
        if (v2.size() != learner::kRcureBySourceV2Bytes)
          throw std::runtime_error("checkpoint entry 'loop.rcure_window.v2' has the wrong size");
        std::memcpy(&rcure_window.totals(), v2.data(), v2.size());  // sum and n; the newest-frame split starts empty
        log->warn("{} was written before the newest-frame r_cure split: the next diagnostics row's rcure_new_* "
                  "columns count only the updates after the resume", rp.path);
      } else if (b.count("loop.rcure_window"))
        log->warn("{} holds r_cure by source in the older labelling (by the action taken at o): the next diagnostics "
                  "row counts only the updates after the resume", rp.path);
      if (b.count("loop.rcure_states")) {
        rcure_window.load(learner::get_blob(b, "loop.rcure_states"));
      } else if (rcure_window.totals().n[0] + rcure_window.totals().n[1] + rcure_window.totals().n[2] +
                     rcure_window.totals().n[3] > 0) {
        rcure_window.mark_incomplete();
        log->warn("{} was written before r_cure's per-state bookkeeping: the next diagnostics row's distinct-state "
                  "counts start at the resume and its standard errors are nan", rp.path);
      }
      // A replay refilled from scratch numbers its slots from 0 again: the window's states (keyed by slot) are gone.
      if (refilling) rcure_window.forget_states();
      if (b.count("loop.evaluated_at")) evaluated_at = learner::get_pod<int64_t>(b, "loop.evaluated_at");
      if (!st.at_boundary) {  // a stop mid-episode: continue that episode where the replay still holds it
        if (!b.count("loop.episode"))
          log->warn("{} was written mid-episode by an older rcac-train: the run resumes with a new episode", rp.path);
        else if (refilling)
          log->warn("the replay of the open episode is gone: the run resumes with a new episode");
        else {
          open_episode = b.at("loop.episode");
          open = learner::get_pod<OpenEpisode>(b, "loop.open_episode");
          if (open.action_pending) learner::get_floats(b, "loop.pending_action", action_f);
        }
        st.at_boundary = open_episode.empty();
      }
      const int64_t saved_ranks = b.count("loop.ranks") ? learner::get_pod<int64_t>(b, "loop.ranks") : 1;
      if (saved_ranks != N)
        throw ConfigError("the checkpoint " + rp.path + " was made by " + std::to_string(saved_ranks) +
                          (saved_ranks == 1 ? " rank" : " ranks") + "; resume it with as many" +
                          (saved_ranks > 1 ? " under mpirun" : ""));
      if (N > 1) {  // both collectives on every rank, whatever the first says
        const int64_t hi = o.max_rank(learner.updates()), lo = -o.max_rank(-learner.updates());
        if (hi != learner.updates() || lo != learner.updates())
          throw std::runtime_error("the ranks loaded checkpoints of different updates (" + std::to_string(lo) + " to " +
                                   std::to_string(hi) + ")");
      }
      log->info("resumed from {} (update {}, {} env steps)", rp.path, learner.updates(), st.agent_steps * N * c.action_repeat);
      learner::truncate_csv(o.run_dir + "/train.csv", 0, learner.updates());
      // Rows written after the checkpoint are dropped: evaluations are those before next_eval (an evaluation
      // due at the checkpoint's boundary runs again after the resume).
      learner::truncate_csv(o.run_dir + "/eval.csv", 0, st.next_eval - 1);
      learner::truncate_csv(o.run_dir + "/diagnostics.csv", 0, st.next_eval - 1);
      // The newest evaluation kept is the newest done (a checkpoint older than the end's evaluation, or one written
      // before loop.evaluated_at existed, does not know it): the run's end is never evaluated twice.
      evaluated_at = std::max(evaluated_at, last_csv_value(o.run_dir + "/eval.csv", 0, -1));
    }
    // Rank k's folder holds no config.yaml or eval.csv: it is not a run of its own (rcac-plot, rcac-sweep).
    if (lead) write_text(o.run_dir + "/config.yaml", to_yaml(c));

    ipc::LaneWriter writer(replay, 0);
    learner::TrainCsv train_csv(o.run_dir + "/train.csv", c.train_log_every);
    train_csv.set_window(csv_window);
    std::unique_ptr<learner::EvalCsv> eval_csv;
    if (lead) eval_csv = std::make_unique<learner::EvalCsv>(o.run_dir + "/eval.csv", static_cast<int>(c.eval_episodes));
    // Curiosity diagnostics (pixel modes): the probe set is the same bytes for every run of the task.
    std::unique_ptr<learner::DiagnosticsCsv> diag_csv;
    std::vector<uint8_t> probe;
    if (c.pixels() && lead) {
      probe = make_probe_set(c);
      diag_csv = std::make_unique<learner::DiagnosticsCsv>(o.run_dir + "/diagnostics.csv");
    }
    std::vector<float> weights(learner.policy_floats());
    auto refresh_policy = [&] {
      learner.write_policy(weights);
      policy.load(weights);
    };
    refresh_policy();

    auto save = [&](const char* why) {
      Blobs b;
      learner.save(b);
      b["config"] = to_yaml(c);
      learner::put_pod(b, "loop.state", st);
      learner::TrainCsv::Window w = train_csv.window();
      w.sum.update_ms = 0;  // wall time is not state: a checkpoint depends only on the seed and the config
      learner::put_pod(b, "loop.train_csv_window", w);
      learner::put_pod(b, "loop.rcure_window.v3", rcure_window.totals());
      b["loop.rcure_states"] = rcure_window.save();
      learner::put_pod(b, "loop.evaluated_at", evaluated_at);
      if (N > 1) learner::put_pod<int64_t>(b, "loop.ranks", N);
      b["loop.sampler_rng"] = sampler.rng_state();
      learner::put_rng(b, "loop.act_rng", act_rng);
      learner::put_rng(b, "loop.env_rng", env.env().random());
      if (!st.at_boundary) {  // mid-episode (a stop): the episode continues after a resume
        b["loop.episode"] = env.snapshot();
        learner::put_pod(b, "loop.open_episode", open);
        if (open.action_pending) learner::put_floats(b, "loop.pending_action", action_f);
      }
      // Over several ranks at least two are kept: a rank killed between the ranks' writes leaves the others one
      // newer, and the resume goes back to the one every rank still holds.
      const int keep = static_cast<int>(N > 1 ? std::max<int64_t>(c.checkpoint_keep, 2) : c.checkpoint_keep);
      learner::test_faults::maybe_fail_checkpoint(o.run_dir, learner.updates());
      const std::string p = learner::write_checkpoint_and_replay(o.run_dir, learner.updates(), b, keep,
                                                                 c.checkpoint_replay ? &replay : nullptr);
      log->info("checkpoint ({}) {}", why, p);
    };

    ipc::SampleBatch batch;
    std::vector<double> action(A);
    std::vector<uint8_t> state_bytes;
    std::vector<float> positions;
    auto frame_now = [&] { return replay_payload(env, state_bytes); };
    auto positions_now = [&] { return replay_positions(env, positions); };
    ActionSource source = static_cast<ActionSource>(open.source);
    learner::UpdateStats last{};
    double& ep_return = open.ep_return;
    bool episode_open = false;
    if (!open_episode.empty()) {
      env.restore(open_episode);
      if (!writer.continue_episode()) throw std::runtime_error("the restored replay holds no open episode");
      episode_open = true;
      log->info("continuing episode {} from its control step {}", st.episode, env.env().step_count());
    }
    const auto t_start = std::chrono::steady_clock::now();
    // The run's agent steps over all ranks (each rank steps once per loop iteration, all in lock-step).
    auto run_steps = [&] { return st.agent_steps * N; };
    const int64_t start_env_steps = run_steps() * c.action_repeat;
    auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count(); };

    bool first_pass = true;
    for (;;) {
      const int64_t env_steps = run_steps() * c.action_repeat;
      // A stop asked before the loop ever ran (a signal during start-up) ends it here, before the evaluation due at
      // this point (ten pixel episodes could outlast a scheduler's grace time); a resume evaluates there instead.
      if (first_pass && stop_now()) break;
      first_pass = false;
      if (st.at_boundary) {
        if (episode_open) {
          const double rate = (env_steps - start_env_steps) / std::max(elapsed(), 1e-9);
          log->info("episode {} | env steps {} | return {:.1f} | updates {} | critic {:.4f} actor {:.3f} alpha {:.4f}"
                    " rae {:.5f} | {:.0f} ms/update | {:.0f} env steps/s | ETA {}",
                    st.episode, env_steps, ep_return, learner.updates(), last.critic_loss, last.actor_loss, last.alpha,
                    last.rae_loss, last.update_ms, rate, fmt_duration((c.num_env_steps - env_steps) / rate));
          episode_open = false;
          if (c.checkpoint_every > 0 && learner.updates() - st.last_ckpt >= c.checkpoint_every) {
            st.last_ckpt = learner.updates();
            save("periodic");
          }
        }
        // Every eval_every env steps, and at the run's end whatever eval_every is: eval.csv's last row is the end.
        const bool final_due = env_steps >= c.num_env_steps && evaluated_at != env_steps;
        if ((env_steps >= st.next_eval || final_due) && lead) {
          evaluated_at = env_steps;
          learner::EvalRow row;
          row.env_steps = env_steps, row.agent_steps = run_steps(), row.updates = learner.updates();
          row.returns = evaluator.run(policy);
          eval_csv->add(row);
          log->info("eval at {} env steps: mean {:.1f} std {:.1f} min {:.1f} max {:.1f} ({} episodes)", env_steps,
                    row.mean(), row.std(), row.min(), row.max(), row.returns.size());
          if (diag_csv) {  // the lead rank's replay: its shard of the run's
            learner::DiagnosticsRow d =
                learner::take_diagnostics(replay, c.task, learner, probe.data(), kProbeSize, rcure_window);
            d.env_steps = env_steps, d.agent_steps = run_steps();
            diag_csv->add(d);
            log->info("{}", learner::describe(d));
          }
        }
        while (st.next_eval <= env_steps) st.next_eval += c.eval_every;
        if (env_steps >= c.num_env_steps || stop_now()) break;
        env.reset();
        writer.append(frame_now(), nullptr, 0.0f, true, positions_now());
        ep_return = 0;
        ++st.episode;
        st.at_boundary = false;
        episode_open = true;
      }
      if (stop_now()) break;
      // Act: uniform for the first init_steps agent steps, then π_cure with probability p_c, else π_task.
      if (open.action_pending) {
        // chosen before a stop inside the init burst (restored with the checkpoint): the burst goes on first
      } else if (run_steps() < c.init_steps) {
        for (auto& a : action_f) a = static_cast<float>(act_rng.uniform(-1.0, 1.0));
        source = ActionSource::kRandom;
      } else {
        const bool curious = c.curious() && act_rng.random_sample() < c.p_curious;
        source = curious ? ActionSource::kCurious : ActionSource::kTask;
        for (auto& e : eps) e = static_cast<float>(act_rng.randn());
        policy.act(action_f.data(), env.stacked().data(), env.state().data(), curious, eps.data());
      }
      // Update: the init burst at the first learning step, then one per agent step.
      if (refilling && sampler.candidates() >= static_cast<uint64_t>(c.init_steps)) refilling = false;
      if (N > 1) refilling = o.any_rank(refilling);  // every rank waits for the slowest refill
      if (run_steps() >= c.init_steps && !refilling) {
        if (st.burst_left < 0) st.burst_left = c.init_steps;
        // One update per run agent step: N per loop iteration (each rank stepped once), the burst once.
        const int64_t n = st.burst_left > 0 ? st.burst_left : N;
        // Only the burst (init_steps updates, minutes) listens for a stop between its updates.
        for (int64_t k = 0; k < n && !(st.burst_left > 0 && stop_now()); ++k) {
          if (!sampler.sample(batch, learner.local_batch()))
            throw std::runtime_error("replay holds no transition to sample");
          const learner::UpdateStats u = learner.update(batch);
          if (diag_csv) rcure_window.add(learner, batch);  // only the rank that writes the rows books them
          if (!u.actor_updated) {  // keep the last actor-side values for the console line
            const learner::UpdateStats prev = last;
            last = u;
            last.actor_loss = prev.actor_loss, last.alpha_loss = prev.alpha_loss, last.neg_log_pi = prev.neg_log_pi;
            last.cure_actor_loss = prev.cure_actor_loss;
          } else {
            last = u;
          }
          if (st.burst_left > 0 && --st.burst_left % 100 == 0)
            log->info("init burst: {}/{} updates, {:.0f} ms/update", c.init_steps - st.burst_left, c.init_steps,
                      last.update_ms);
          train_csv.add(u, {env_steps, run_steps()});
        }
        // Stopped inside the burst: the action is chosen but not taken; the checkpoint keeps it for the resume.
        open.action_pending = st.burst_left > 0;
        open.source = static_cast<int32_t>(source);
        if (open.action_pending) break;
        refresh_policy();
      }
      for (int i = 0; i < A; ++i) action[i] = action_f[i];
      const AgentStep s = env.step(action);
      writer.append(frame_now(), action_f.data(), static_cast<float>(s.reward), false, positions_now(), source);
      ep_return += s.reward;
      ++st.agent_steps;
      if (s.last) st.at_boundary = true;
    }
    save(g_stop.load() ? "stop" : "end");
    log->info("{} after {} env steps, {} updates, {:.0f} s", g_stop.load() ? "stopped" : "finished",
              run_steps() * c.action_repeat, learner.updates(), elapsed());
    if (g_stop.load() && run_steps() * c.action_repeat < c.num_env_steps)
      log->info("continue it: {}rcac-train --resume {}", N > 1 ? "mpirun -np " + std::to_string(N) + " " : "",
                tools::shell_quoted(std::filesystem::absolute(o.run_dir).lexically_normal().string()));
    return 0;
  } catch (const ConfigError& e) {
    log->error("{}", e.what());
    return 2;
  } catch (const learner::NonFiniteError& e) {
    if (e.agreed && o.exit_agreed) *o.exit_agreed = true;
    log->error("stopping: {} — no checkpoint written after it; the last good checkpoint is kept", e.what());
    return 3;
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return 1;
  }
}

}  // namespace rcac::train
