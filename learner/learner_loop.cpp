// learner_loop.cpp — the learner process's loop over the shared segments. Stops when the control block asks (or
// on SIGINT/SIGTERM/SIGHUP/SIGUSR1, which only set the stop request), always through one exit path that writes the
// checkpoint; over several ranks every rank leaves the loop after the same update.
#include "learner/learner_loop.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>

#include "common/logging.h"
#include "common/nn/parallel.h"
#include "common/stop_signals.h"
#include "ipc/control.h"
#include "ipc/gallery.h"
#include "ipc/limiter.h"
#include "ipc/replay.h"
#include "ipc/weight_board.h"
#include "learner/checkpoint.h"
#include "learner/diagnostics.h"
#include "learner/finite_guard.h"
#include "learner/metrics.h"
#include "learner/rcac_update.h"
#include "learner/test_faults.h"

namespace rcac::learner {

namespace {
volatile std::sig_atomic_t g_signal = 0;
void on_signal(int) { g_signal = 1; }

// The gallery: the first kGalleryItems/2 samples of the batch and the kGalleryItems/2 highest r_cure ones, each
// with the newest frame of o and the decoder's reconstruction of it (target space [−0.5, 0.5) → 0..255).
ipc::Gallery make_gallery(const RcacLearner& learner, const ipc::SampleBatch& b, const ipc::ReplayHeader& h) {
  ipc::Gallery g;
  g.height = static_cast<int>(h.height), g.width = static_cast<int>(h.width);
  g.update = static_cast<uint64_t>(learner.updates());
  const std::span<const float> J = learner.last_rae_objective();
  const float* rec = learner.last_reconstruction();
  const size_t px = 3ull * h.height * h.width, P = px * h.frame_stack, newest = P - px;
  std::vector<int> order(b.size);
  for (int i = 0; i < b.size; ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](int x, int y) { return J[x] > J[y]; });
  const int half = ipc::kGalleryItems / 2;
  auto add = [&](int i, int rank) {
    ipc::GalleryItem it;
    it.r_cure = J[i], it.lane = b.lane[i], it.index = b.index[i] - 1, it.rank = rank;
    it.frame.assign(b.obs.begin() + static_cast<long>(i * P + newest), b.obs.begin() + static_cast<long>(i * P + P));
    it.reconstruction.resize(px);
    for (size_t k = 0; k < px; ++k)
      it.reconstruction[k] = static_cast<uint8_t>(std::clamp((rec[i * P + newest + k] + 0.5f) * 256.0f, 0.0f, 255.0f));
    g.items.push_back(std::move(it));
  };
  for (int i = 0; i < std::min(half, b.size); ++i) add(i, 0);
  for (int r = 0; r < std::min(half, b.size); ++r) add(order[r], r + 1);
  return g;
}

std::string host_name() {
  char h[64] = {};
  ::gethostname(h, sizeof h - 1);
  return h;
}
}  // namespace

std::string start_up_lines(const TrainConfig& c) {
  std::string s;
  for (const auto& f : config_fields()) s += std::string(f.key) + "=" + value_text(c, f) + "\n";
  s += "layout.control=" + std::to_string(ipc::kControlLayoutVersion) + "\n";
  s += "layout.replay=" + std::to_string(ipc::kReplayLayoutVersion) + "\n";
  s += "layout.weights=" + std::to_string(ipc::kWeightsLayoutVersion) + "\n";
  return s;
}

void install_learner_stop_handlers() { install_stop_signals(on_signal); }

int run_learner_process(const LearnerProcessOptions& o) {
  const TrainConfig& c = o.config;
  std::filesystem::create_directories(o.run_dir);
  auto log = make_logger("learner", o.run_dir + "/learner.log", !o.quiet);
  install_stop_signals(on_signal);
  nn::set_threads(static_cast<int>(c.threads));
  std::unique_ptr<ipc::Control> control;
  int slot = -1;
  auto agree = [&] {  // this exit is every rank's
    if (o.exit_agreed) *o.exit_agreed = true;
  };
  try {
    ipc::ControlConfig cc;
    cc.run_id = o.run_id;
    cc.config_hash = config_hash(c);
    // The replay's action and state sizes come from its own header (the learner does not know the task).
    ipc::Replay replay = ipc::Replay::attach_any(o.run_id, cc.config_hash, ipc::Access::kReadOnly);
    control = std::make_unique<ipc::Control>(ipc::Control::attach(cc, ipc::Access::kReadWrite));
    const ipc::ReplayHeader& rh = replay.header();
    RankGroup* const group = o.group;
    const int64_t N = group ? group->ranks() : 1;
    const bool lead = !group || group->rank() == 0;
    if (group) {
      if (const std::string why = group->compare_lines(start_up_lines(c), "the configuration"); !why.empty()) {
        log->error("refused: {} (every rank must run the same build with the same configuration)", why);
        agree();
        return 2;
      }
      if (static_cast<int64_t>(control->block().ranks) != N)
        throw std::runtime_error("the control block is of a run over " + std::to_string(control->block().ranks) +
                                 " ranks, MPI has " + std::to_string(N));
      if (control->block().rank != static_cast<uint64_t>(group->rank()))
        throw std::runtime_error("this node's control block is rank " + std::to_string(control->block().rank) +
                                 "'s, MPI says this learner is rank " + std::to_string(group->rank()) +
                                 " (the launcher and MPI disagree about the ranks)");
    }
    RcacLearner learner(c, static_cast<int>(rh.state_dim), static_cast<int>(rh.action_dim),
                        group ? DataParallel{group->rank(), static_cast<int>(N), &group->reducer()} : DataParallel{});
    ipc::BoardConfig bc{o.run_id, cc.config_hash, learner.policy_floats(), ipc::kRunWeightBuffers};
    ipc::WeightBoard board = ipc::WeightBoard::attach(bc, ipc::Access::kReadWrite);
    std::unique_ptr<ipc::WeightBoard> gallery;  // optional: made by rcac-launch for pixel runs
    if (c.pixels()) {
      try {
        gallery = std::make_unique<ipc::WeightBoard>(ipc::WeightBoard::attach(
            {o.run_id, cc.config_hash, ipc::gallery_floats(static_cast<int>(rh.height), static_cast<int>(rh.width)),
             2, ipc::SegmentKind::kGallery},
            ipc::Access::kReadWrite));
      } catch (const ipc::SegmentError& e) {
        log->warn("no gallery segment ({}): reconstructions are not published", e.what());
      }
    }
    ipc::ControlBlock& cb = control->block();
    slot = control->claim_slot(ipc::Role::kLearner, ::getpid());
    if (slot < 0) throw std::runtime_error("no free process slot in the control block");
    ipc::ProcessSlot& me = cb.procs[slot];
    std::string sampler_rng;  // the resumed run's replay sampler state (checkpoints before it had none)
    int64_t diag_from = 0;    // env steps of the checkpoint: diagnostics rows after it are dropped
    if (o.resume) {
      const ResumePoint rp = load_resume_point(o.run_dir, c, o.resume_at);
      for (const auto& why : rp.skipped) log->warn("skipping checkpoint: {}", why);
      const Blobs& b = rp.blobs;
      learner.load(b);
      if (b.count("run.sampler_rng"))
        sampler_rng = get_blob(b, "run.sampler_rng");
      else
        log->warn("checkpoint holds no replay sampler state (made by an older rcac): sampling from a fresh seed");
      log->info("resumed learner from {} (update {})", rp.path, learner.updates());
      const uint64_t counted = cb.updates.load(std::memory_order_acquire);
      if (counted != static_cast<uint64_t>(learner.updates()))
        throw std::runtime_error("the control block counts " + std::to_string(counted) + " updates, the checkpoint " +
                                 std::to_string(learner.updates()) + ": resume a run with rcac-launch --resume");
      truncate_csv(o.run_dir + "/train.csv", 0, learner.updates());
      if (b.count("run.agent_steps"))  // the node's agent steps: the run's are N times as many
        diag_from = static_cast<int64_t>(get_pod<uint64_t>(b, "run.agent_steps")) * c.action_repeat * N;
      truncate_csv(o.run_dir + "/diagnostics.csv", 0, diag_from);
    }
    if (group) {
      const std::string why = group->compare_value(static_cast<uint64_t>(learner.updates()), "the resume point");
      if (!why.empty())
        throw std::runtime_error(why + " (update " + std::to_string(learner.updates()) + " here): each rank resumes "
                                 "from its newest intact checkpoint, and a rank ended before writing its last one; "
                                 "move the newer ckpt-*.rcac (and .replay) of the ranks ahead out of their "
                                 "directories and resume again from the update they all have");
    }
    std::vector<float> weights(learner.policy_floats());
    uint64_t version = board.latest_version();
    // Each publication is stamped with the run's agent steps at the update that made it (the first, with the counts
    // the run starts from: a fresh run's untrained weights belong at 0 env steps, whatever the actors did since).
    uint64_t published_at = 0;  // the newest publication's stamp (run agent steps)
    auto publish = [&](uint64_t agent_steps) {
      published_at = agent_steps;
      learner.write_policy(weights);
      board.publish(weights, ++version, {agent_steps, static_cast<uint64_t>(learner.updates())});
      cb.learner.published_version.store(version, std::memory_order_relaxed);
      me.weight_version.store(version, std::memory_order_relaxed);
    };
    // Weights of no update (a fresh run, or one resumed before its first update) belong at 0 env steps.
    publish(learner.updates() == 0 ? 0 : cb.origin_steps * std::max<uint64_t>(1, cb.ranks));
    ipc::ReplayRatioLimiter limiter(cb);
    // Each rank draws its own rows from its own shard (rank 0: a one-node run's draws); the networks' initialisation
    // and the update's noise stay shared.
    const uint64_t my_rank = group ? static_cast<uint64_t>(group->rank()) : 0;
    ipc::ReplaySampler sampler(replay, (static_cast<uint64_t>(c.seed) + 7919 * my_rank) * 0x9E3779B97F4A7C15ULL + 11);
    if (!sampler_rng.empty()) sampler.set_rng_state(sampler_rng);
    std::optional<TrainCsv> train_csv;  // rank 0's (the run's) only
    if (lead) train_csv.emplace(o.run_dir + "/train.csv", c.train_log_every);
    ipc::SampleBatch batch;
    std::vector<float> gallery_block(gallery ? gallery->floats() : 0);
    uint64_t gallery_version = 0;
    me.status.store(static_cast<uint32_t>(ipc::ProcStatus::kWaiting), std::memory_order_relaxed);
    log->info("learner attached to run {} ({} lanes, {} floats of policy weights); waiting for {} transitions",
              o.run_id, rh.lanes, weights.size(), c.init_steps);
    int64_t last_ckpt = learner.updates();
    double rate = 0;
    auto t_rate = std::chrono::steady_clock::now();
    int64_t n_rate = 0;
    auto save = [&](const char* why) {
      Blobs b;
      learner.save(b);
      b["config"] = to_yaml(c);
      put_pod(b, "run.agent_steps", cb.agent_steps.load(std::memory_order_acquire));
      put_pod(b, "run.lanes", rh.lanes);
      if (N > 1) put_pod<int64_t>(b, "run.ranks", N);
      b["run.sampler_rng"] = sampler.rng_state();
      // The replay is copied slot by slot while the actors go on writing (a slot caught mid-write is left out).
      // Over several ranks at least two are kept: a rank killed between the ranks' writes leaves the others one
      // newer, and the resume goes back to the one every rank still holds.
      const int keep = static_cast<int>(N > 1 ? std::max<int64_t>(c.checkpoint_keep, 2) : c.checkpoint_keep);
      test_faults::maybe_fail_checkpoint(o.run_dir, learner.updates());
      const auto p = write_checkpoint_and_replay(o.run_dir, learner.updates(), b, keep,
                                                 c.checkpoint_replay ? &replay : nullptr);
      log->info("checkpoint ({}) {}", why, p);
    };
    // Diagnostics at every eval_every env steps (the evaluator's schedule), pixel runs whose replay keeps positions.
    std::unique_ptr<DiagnosticsCsv> diag_csv;
    if (lead && c.pixels() && rh.positions) diag_csv = std::make_unique<DiagnosticsCsv>(o.run_dir + "/diagnostics.csv");
    int64_t next_diag = o.resume ? (diag_from / c.eval_every + 1) * c.eval_every : 0;
    // The run's end (the evaluator's final evaluation is there too): one row at it, whatever eval_every is.
    const int64_t end_env_steps = static_cast<int64_t>(cb.target_agent_steps * std::max<uint64_t>(1, cb.ranks)) *
                                  c.action_repeat;
    int64_t last_diag = diag_csv && o.resume ? last_csv_value(o.run_dir + "/diagnostics.csv", 0, -1) : -1;
    RcureWindow rcure_window;
    auto diagnostics = [&](int64_t env_steps, uint64_t agent_steps) {
      const int n_probe = static_cast<int>(o.probe.size() / (3ull * rh.height * rh.width * rh.frame_stack));
      DiagnosticsRow d = take_diagnostics(replay, c.task, learner, o.probe.data(), n_probe, rcure_window);
      d.env_steps = env_steps, d.agent_steps = static_cast<int64_t>(agent_steps);
      diag_csv->add(d);
      log->info("{}", describe(d));
    };
    // The ranks table (rank 0 asks every kGatherSeconds; every rank's row goes to every rank's control block) and
    // the state-hash check.
    constexpr double kGatherSeconds = 3.0;
    auto last_gather = std::chrono::steady_clock::now() - std::chrono::seconds(60);
    uint64_t gather_steps = cb.agent_steps.load(std::memory_order_acquire);
    uint64_t checked_hash = group && c.sync_check_every > 0 ? learner.state_hash() : 0;
    auto gather_ranks = [&] {
      const auto now = std::chrono::steady_clock::now();
      const double dt = std::chrono::duration<double>(now - last_gather).count();
      ipc::RankRow row;
      row.rank = group->rank(), row.pid = ::getpid();
      std::snprintf(row.host, sizeof row.host, "%s", host_name().c_str());
      row.updates = static_cast<uint64_t>(learner.updates());
      row.agent_steps = cb.agent_steps.load(std::memory_order_acquire);
      row.agent_steps_per_s = dt < 30 ? static_cast<double>(row.agent_steps - gather_steps) / dt : 0;
      // The newest state check's hash (0 with the check off): the table never hashes the state itself.
      row.param_hash = checked_hash;
      gather_steps = row.agent_steps, last_gather = now;
      control->write_ranks(group->gather(row));  // every node's inspector shows the run's ranks
    };
    bool diverged = false;
    const uint64_t base = cb.updates.load(std::memory_order_acquire);
    for (;;) {
      if (!group && (control->stop_requested() || g_signal)) break;
      control->heartbeat(slot);
      if (diag_csv) {
        const uint64_t agent_now = control->run_agent_steps();
        const int64_t env_now = static_cast<int64_t>(agent_now) * c.action_repeat;
        const bool final_due = end_env_steps > 0 && env_now >= end_env_steps && last_diag < end_env_steps;
        if (env_now >= next_diag || final_due) {
          diagnostics(env_now, agent_now);
          last_diag = env_now;
          while (next_diag <= env_now) next_diag += c.eval_every;
        }
      }
      const uint64_t done = cb.updates.load(std::memory_order_acquire);
      const bool allowed = limiter.wait_for_update(done + 1, 100000);
      // The run's end reached and no update left to do: the weights are the run's final ones. Published again with
      // the end's stamp where the newest publication is older (a ratio below 1, publish_every above 1), so that the
      // final evaluation, which waits for weights made at the end, has them.
      if (!allowed && end_env_steps > 0 && static_cast<int64_t>(published_at) * c.action_repeat < end_env_steps) {
        const uint64_t now = control->run_agent_steps();
        if (static_cast<int64_t>(now) * c.action_repeat >= end_env_steps) publish(now);
      }
      if (group) {
        // Every rank makes the same collectives in the same order: one agreement per iteration, then (all ready)
        // the update's gradient means. A rank that stopped or sampled alone would leave the others waiting.
        // Ready: the limiter allows an update and the shard holds transitions to draw; the batch is drawn only
        // once every rank is ready (a batch drawn and dropped would move this rank's sampler for nothing).
        const bool ready = allowed && sampler.candidates() > 0;
        const bool gather_due = lead && std::chrono::duration<double>(std::chrono::steady_clock::now() -
                                                                      last_gather).count() >= kGatherSeconds;
        const Agreement a = group->agree(control->stop_requested() || g_signal, ready, gather_due);
        if (a.gather) gather_ranks();
        if (a.stop) break;
        if (!a.all_ready) continue;
        if (!sampler.sample(batch, learner.local_batch()))  // ends the job (MPI_Abort): no rank may go on alone
          throw std::runtime_error("the replay shard held transitions but none could be drawn");
      } else if (!allowed) {
        continue;
      }
      if (done == base) {
        me.status.store(static_cast<uint32_t>(ipc::ProcStatus::kRunning), std::memory_order_relaxed);
        cb.run_state.store(static_cast<uint32_t>(ipc::RunState::kTraining), std::memory_order_release);
      }
      if (!group && !sampler.sample(batch, static_cast<int>(c.batch_size))) continue;
      const UpdateStats s = learner.update(batch);
      if (diag_csv) rcure_window.add(learner, batch);  // only the rank that writes the rows books them
      cb.learner.update_ms.store(s.update_ms, std::memory_order_relaxed);  // before the count names this update
      limiter.update_done();
      const uint64_t agent_steps = control->run_agent_steps();
      // Every publish_every updates, and every update once the run's end is reached: the final evaluation waits for
      // weights made at the end.
      const bool at_end = end_env_steps > 0 && static_cast<int64_t>(agent_steps) * c.action_repeat >= end_env_steps;
      if (learner.updates() % c.publish_every == 0 || at_end) publish(agent_steps);
      if (train_csv) train_csv->add(s, {static_cast<int64_t>(agent_steps) * c.action_repeat, static_cast<int64_t>(agent_steps)});
      ipc::LearnerStats& ls = cb.learner;
      ls.critic_loss.store(s.critic_loss, std::memory_order_relaxed);
      ls.rae_loss.store(s.rae_loss, std::memory_order_relaxed);
      ls.cure_critic_loss.store(s.cure_critic_loss, std::memory_order_relaxed);
      if (s.actor_updated) {
        ls.actor_loss.store(s.actor_loss, std::memory_order_relaxed);
        ls.alpha_loss.store(s.alpha_loss, std::memory_order_relaxed);
        ls.cure_actor_loss.store(s.cure_actor_loss, std::memory_order_relaxed);
      }
      ls.alpha.store(s.alpha, std::memory_order_relaxed);
      ls.alpha_cure.store(s.alpha_cure, std::memory_order_relaxed);
      ls.rcure_mean.store(s.rcure_mean, std::memory_order_relaxed);
      ls.rcure_max.store(s.rcure_max, std::memory_order_relaxed);
      ls.q_mean.store(s.q_mean, std::memory_order_relaxed);
      ls.sample_retries.store(sampler.overwritten_retries(), std::memory_order_relaxed);
      if (sampler.checksum_failures() != ls.checksum_failures.load(std::memory_order_relaxed)) {
        ls.checksum_failures.store(sampler.checksum_failures(), std::memory_order_relaxed);
        log->error("{} sampled transitions failed their checksum (drawn again)", sampler.checksum_failures());
      }
      if (gallery && learner.updates() % 20 == 0) {
        ipc::pack_gallery(make_gallery(learner, batch, rh), gallery_block);
        gallery->publish(gallery_block, ++gallery_version);
      }
      me.steps.store(static_cast<uint64_t>(learner.updates()), std::memory_order_relaxed);
      ++n_rate;
      const auto now = std::chrono::steady_clock::now();
      const double dt = std::chrono::duration<double>(now - t_rate).count();
      if (dt >= 2.0) {
        rate = n_rate / dt, n_rate = 0, t_rate = now;
        me.rate.store(rate, std::memory_order_relaxed);
        log->info("update {} | agent steps {} | critic {:.4f} rae {:.5f} alpha {:.4f} | {:.2f} updates/s",
                  learner.updates(), agent_steps, s.critic_loss, s.rae_loss, s.alpha, rate);
      }
      if (group && c.sync_check_every > 0 && learner.updates() % c.sync_check_every == 0) {
        checked_hash = learner.state_hash();
        const std::string why = group->compare_value(checked_hash, "the learner's state hash");
        if (!why.empty()) {
          log->error("stopping: {} after update {} — the ranks' networks diverged; the last checkpoint (before it) "
                     "is kept", why, learner.updates());
          diverged = true;
          break;
        }
      }
      if (c.checkpoint_every > 0 && learner.updates() - last_ckpt >= c.checkpoint_every) {
        last_ckpt = learner.updates();
        save("periodic");
      }
    }
    if (diverged) {
      agree();
      control->block().run_state.store(static_cast<uint32_t>(ipc::RunState::kFailed), std::memory_order_release);
      control->request_stop();
      control->release_slot(slot, ipc::ProcStatus::kFailed);
      return 1;
    }
    if (group) gather_ranks();  // the table's last rows: every rank's final counts
    // The run's end reached but the stop came before the loop took its row (the evaluator's final evaluation can
    // end first): the row at the end is taken now.
    if (diag_csv && end_env_steps > 0 && last_diag < end_env_steps) {
      const uint64_t agent_now = control->run_agent_steps();
      if (static_cast<int64_t>(agent_now) * c.action_repeat >= end_env_steps)
        diagnostics(static_cast<int64_t>(agent_now) * c.action_repeat, agent_now);
    }
    save("stop");
    control->release_slot(slot, ipc::ProcStatus::kStopped);
    log->info("learner stopped after {} updates", learner.updates());
    return 0;
  } catch (const NonFiniteError& e) {
    if (e.agreed) agree();
    log->error("stopping: {} — no checkpoint written after it; the last good checkpoint is kept", e.what());
    if (control) {
      control->block().run_state.store(static_cast<uint32_t>(ipc::RunState::kFailed), std::memory_order_release);
      control->request_stop();
      if (slot >= 0) control->release_slot(slot, ipc::ProcStatus::kFailed);
    }
    return 3;
  } catch (const ipc::SegmentError& e) {
    log->error("cannot attach to run {}: {}", o.run_id, e.what());
    return 4;
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    if (control && slot >= 0) control->release_slot(slot, ipc::ProcStatus::kFailed);
    return 1;
  }
}

}  // namespace rcac::learner
