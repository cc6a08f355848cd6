// bench_system.cpp — runs rcac-launch --no-eval at a replay ratio (default 1, as a real run) for each actor count,
// samples the control block from outside (read-only) over a measured window after a warm-up — rates, and the
// learner's own time of every update it sees — stops the run with SIGTERM and removes its directory; then measures
// the stages alone in this process, the learner's update among them, so that the update inside the running system
// and alone are compared in one run. Prints a table (or JSON); never asserts timings.
#include "tools/bench/bench_system.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <thread>

#include "actor/environment.h"
#include "actor/evaluate.h"
#include "common/config.h"
#include "common/coverage.h"
#include "common/nn/parallel.h"
#include "common/numpy_random.h"
#include "common/policy.h"
#include "common/project_paths.h"
#include "ipc/control.h"
#include "ipc/replay.h"
#include "learner/rcac_update.h"
#include "tools/bench/bench_common.h"
#include "tools/bench/bench_env.h"
#include "tools/launch/child_process.h"

namespace rcac::bench {
namespace {

namespace fs = std::filesystem;

struct Options {
  std::string actors = "1,2";
  double seconds = 20;
  double warmup = -1;  // default: max(5, seconds / 4)
  std::string quality = "dmc";
  std::string task = "cartpole_swingup";
  std::string mode = "rcac";
  std::vector<std::string> sets;
  double replay_ratio = 1;
  bool json = false;
  bool stages_only = false;
};

double median_of(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

struct SystemResult {
  int actors = 0;
  double agent_steps_per_s = 0, frames_per_s = 0, env_steps_per_s = 0, updates_per_s = 0;
  double policy_lag_updates = 0;  // mean over samples of (newest published − each actor's version) × publish_every
  std::vector<double> actor_frames_per_s;
  double system_update_ms = 0;  // median of RcacLearner::update's own time over the updates seen in the window
  size_t updates_timed = 0;
};

TrainConfig bench_config(const Options& o, int actors) {
  ConfigSources src;
  src.configs_dir = configs_dir();
  src.task_override = o.task;
  src.sets = {"mode=" + o.mode, "render_quality=" + o.quality, "replay_ratio=" + std::to_string(o.replay_ratio),
              "checkpoint_every=0",
              "init_steps=" + std::to_string(32), "actors=" + std::to_string(actors)};
  for (const auto& s : o.sets) src.sets.push_back(s);
  return load_config(src);
}

std::vector<std::string> set_args(const TrainConfig& c, const Options& o) {
  std::vector<std::string> a = {"--task", c.task, "--mode", c.mode, "--set", "render_quality=" + c.render_quality,
                                "--set", "replay_ratio=" + std::to_string(o.replay_ratio), "--set", "checkpoint_every=0", "--set",
                                "init_steps=" + std::to_string(c.init_steps)};
  for (const auto& s : o.sets) a.insert(a.end(), {"--set", s});
  return a;
}

SystemResult run_system(const Options& o, int actors) {
  const TrainConfig c = bench_config(o, actors);
  const std::string dir = (fs::temp_directory_path() / ("rcac-bench-system-" + std::to_string(::getpid()) + "-" +
                                                        std::to_string(actors))).string();
  fs::remove_all(dir);
  std::vector<std::string> argv = {tools::own_bin_dir() + "/rcac-launch", "--actors", std::to_string(actors),
                                   "--run-dir", dir, "--quiet", "--no-eval"};
  for (const auto& a : set_args(c, o)) argv.push_back(a);
  fs::create_directories(dir);
  const pid_t pid = tools::spawn(argv, dir + "/bench.out");
  auto cleanup = [&] {
    kill(pid, SIGTERM);
    int st = 0;
    waitpid(pid, &st, 0);
    fs::remove_all(dir);
  };
  // Find the run (its control block names the directory) and wait until the learner updates.
  std::unique_ptr<ipc::Control> control;
  const std::string abs = fs::absolute(dir).string();
  const double t_start = now_s();
  while (!control && now_s() - t_start < 120) {
    for (const auto& r : ipc::list_runs()) {
      try {
        auto cand = std::make_unique<ipc::Control>(ipc::Control::attach_any(r, ipc::Access::kReadOnly));
        if (std::string(cand->block().run_dir) == abs) control = std::move(cand);
      } catch (const ipc::SegmentError&) {
      }
    }
    if (!control) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (!control) {
    cleanup();
    throw std::runtime_error("rcac-launch did not start a run (see " + dir + "/bench.out)");
  }
  const ipc::ControlBlock& b = control->block();
  // Past the burst (init_steps updates while the actors wait): the steady state is what a run spends its time in.
  while (b.updates.load() <= static_cast<uint64_t>(c.init_steps) && now_s() - t_start < 600)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const double warm = o.warmup >= 0 ? o.warmup : std::max(5.0, o.seconds / 4);
  std::this_thread::sleep_for(std::chrono::duration<double>(warm));
  auto actor_steps = [&] {
    std::vector<uint64_t> v(actors, 0);
    for (const auto& p : b.procs)
      if (p.pid.load() && p.role.load() == static_cast<uint32_t>(ipc::Role::kActor) && p.lane.load() < static_cast<uint32_t>(actors))
        v[p.lane.load()] = p.steps.load();
    return v;
  };
  const uint64_t s0 = b.agent_steps.load(), u0 = b.updates.load();
  const auto a0 = actor_steps();
  const double t0 = now_s();
  double lag_sum = 0;
  long lag_n = 0;
  std::vector<double> update_ms;
  uint64_t seen = b.updates.load();
  int tick = 0;
  while (now_s() - t0 < o.seconds) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    // The learner stores each update's own time before it counts the update: a new count names a new time.
    if (const uint64_t u = b.updates.load(); u != seen) {
      if (u == seen + 1) update_ms.push_back(b.learner.update_ms.load());  // (skipped: two updates in one tick)
      seen = u;
    }
    if (++tick % 12) continue;  // the lag every ≈ 250 ms
    const uint64_t pub = b.learner.published_version.load();
    for (const auto& p : b.procs)
      if (p.pid.load() && p.role.load() == static_cast<uint32_t>(ipc::Role::kActor) && p.weight_version.load() > 0) {
        lag_sum += static_cast<double>(pub - std::min(pub, p.weight_version.load())) * static_cast<double>(c.publish_every);
        ++lag_n;
      }
  }
  const double dt = now_s() - t0;
  SystemResult r;
  r.actors = actors;
  r.agent_steps_per_s = static_cast<double>(b.agent_steps.load() - s0) / dt;
  r.frames_per_s = r.agent_steps_per_s;  // one rendered frame per agent step
  r.env_steps_per_s = r.agent_steps_per_s * static_cast<double>(c.action_repeat);
  r.updates_per_s = static_cast<double>(b.updates.load() - u0) / dt;
  r.policy_lag_updates = lag_n ? lag_sum / static_cast<double>(lag_n) : 0;
  r.system_update_ms = median_of(update_ms);
  r.updates_timed = update_ms.size();
  const auto a1 = actor_steps();
  for (int l = 0; l < actors; ++l) r.actor_frames_per_s.push_back(static_cast<double>(a1[l] - a0[l]) / dt);
  control.reset();
  cleanup();
  return r;
}

struct Stages {
  double physics_agent_steps_per_s = 0, render_fps = 0, infer_per_s = 0, insert_per_s = 0, updates_per_s = 0;
  double update_ms = 0;
};

Stages run_stages(const Options& o) {
  const TrainConfig c = bench_config(o, 1);
  Stages s;
  // The learner's threads as the run has them: the config's, or OpenMP's default (captured before the one-thread
  // stages below change it).
  const int learner_threads = c.threads > 0 ? static_cast<int>(c.threads) : nn::threads();
  s.physics_agent_steps_per_s = physics_rate(c.task, 1.0) / static_cast<double>(c.action_repeat);
  s.render_fps = c.pixels() ? render_rate(c.task, static_cast<int>(c.image_size), parse_render_quality(c.render_quality), 1.5) : 0;
  Environment probe(c.task, 0);
  const int A = probe.action_size(), obs = probe.observation_size();
  nn::set_threads(1);
  {
    Policy policy(c, obs, A);
    std::vector<float> w(policy.floats());
    NumpyRandomState rng(1);
    for (auto& x : w) x = static_cast<float>(rng.randn() * 0.05);
    policy.load(w);
    const size_t px = 3ull * c.frame_stack * c.image_size * c.image_size;
    std::vector<uint8_t> pixels(px, 90);
    std::vector<double> state(obs, 0.1);
    std::vector<float> act(A), eps(A, 0.1f);
    s.infer_per_s = rate(1.0, [&] { policy.act(act.data(), pixels.data(), state.data(), c.curious(), eps.data()); });
  }
  ipc::ReplayConfig rc;
  rc.run_id = "bench-sys-" + std::to_string(::getpid());
  rc.capacity = std::min<uint64_t>(static_cast<uint64_t>(c.replay_capacity), 20000);
  rc.height = rc.width = static_cast<uint32_t>(c.image_size);
  rc.frame_stack = c.pixels() ? static_cast<uint32_t>(c.frame_stack) : 1;
  rc.action_dim = static_cast<uint32_t>(A);
  rc.state_dim = c.pixels() ? 0 : static_cast<uint32_t>(obs);
  rc.positions = c.pixels() ? static_cast<uint32_t>(coverage_spec(c.task).qpos_size) : 0;
  ipc::Segment::remove(rc.run_id, ipc::SegmentKind::kReplay);
  {
    ipc::Replay replay = ipc::Replay::create(rc);
    std::vector<uint8_t> frame(replay.header().frame_bytes);
    NumpyRandomState rng(2);
    for (auto& p : frame) p = static_cast<uint8_t>(rng.random_sample() * 256);
    std::vector<float> a(A, 0.1f);
    ipc::LaneWriter w(replay, 0);
    uint64_t i = 0;
    s.insert_per_s = rate(1.0, [&] { w.append(frame.data(), a.data(), 0.5f, i++ % 500 == 0); });
    nn::set_threads(learner_threads);
    learner::RcacLearner learner(c, obs, A);
    ipc::ReplaySampler sampler(replay, 3);
    ipc::SampleBatch batch;
    sampler.sample(batch, static_cast<int>(c.batch_size));
    learner.update(batch), learner.update(batch);  // warm-up (workspaces, page faults)
    const int n = 12;  // six 2-update cycles (actors on every 2nd update): the median, as inside the system
    std::vector<double> ms;
    const double t0 = now_s();
    for (int k = 0; k < n; ++k) {
      sampler.sample(batch, static_cast<int>(c.batch_size));
      ms.push_back(learner.update(batch).update_ms);
    }
    s.update_ms = median_of(ms);
    s.updates_per_s = n / (now_s() - t0);
  }
  ipc::Segment::remove(rc.run_id, ipc::SegmentKind::kReplay);
  return s;
}

std::vector<int> parse_counts(const std::string& s) {
  std::vector<int> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const int n = std::stoi(item);
    if (n < 1 || n > 60) throw std::invalid_argument("--actors: counts must be 1..60");
    v.push_back(n);
  }
  if (v.empty()) throw std::invalid_argument("--actors: give at least one count");
  return v;
}

void run(const Options& o) {
  const auto counts = parse_counts(o.actors);
  std::vector<SystemResult> results;
  for (int n : o.stages_only ? std::vector<int>{} : counts) {
    if (!o.json) std::fprintf(stderr, "rcac-bench system: %d actor(s), %.0f s after a warm-up ...\n", n, o.seconds);
    results.push_back(run_system(o, n));
  }
  if (!o.json) std::fprintf(stderr, "rcac-bench system: stages alone ...\n");
  const Stages st = run_stages(o);
  // One actor's ceiling from its stages alone: physics, render, inference and insert in series.
  const double serial = 1.0 / (1.0 / st.physics_agent_steps_per_s + (st.render_fps > 0 ? 1.0 / st.render_fps : 0) +
                               1.0 / st.infer_per_s + 1.0 / st.insert_per_s);
  if (o.stages_only && o.json) {
    std::cout << nlohmann::json{{"physics_agent_steps_per_s", st.physics_agent_steps_per_s}, {"render_fps", st.render_fps},
                                {"inference_per_s", st.infer_per_s}, {"lane_inserts_per_s", st.insert_per_s},
                                {"learner_updates_per_s", st.updates_per_s}, {"learner_update_ms", st.update_ms},
                                {"one_actor_ceiling_agent_steps_per_s", serial}}
                     .dump(2)
              << "\n";
    return;
  }
  if (o.json) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& r : results)
      out.push_back({{"actors", r.actors}, {"agent_steps_per_s", r.agent_steps_per_s}, {"frames_per_s", r.frames_per_s},
                     {"env_steps_per_s", r.env_steps_per_s}, {"updates_per_s", r.updates_per_s},
                     {"policy_lag_updates", r.policy_lag_updates}, {"actor_frames_per_s", r.actor_frames_per_s},
                     {"replay_ratio", o.replay_ratio}, {"system_update_ms", r.system_update_ms},
                     {"updates_timed", r.updates_timed}, {"learner_update_ms", st.update_ms},
                     {"system_over_alone", st.update_ms > 0 ? r.system_update_ms / st.update_ms : 0},
                     {"scaling_vs_first", results[0].agent_steps_per_s > 0 ? r.agent_steps_per_s / results[0].agent_steps_per_s : 0},
                     {"stages_alone", {{"physics_agent_steps_per_s", st.physics_agent_steps_per_s},
                                       {"render_fps", st.render_fps}, {"inference_per_s", st.infer_per_s},
                                       {"lane_inserts_per_s", st.insert_per_s}, {"learner_updates_per_s", st.updates_per_s},
                                       {"one_actor_ceiling_agent_steps_per_s", serial}}},
                     {"task", o.task}, {"mode", o.mode}, {"quality", o.quality}, {"machine", machine_line()}});
    std::cout << out.dump(2) << "\n";
    return;
  }
  std::printf("rcac-bench system — %s, %s, render %s, replay ratio %s; %s\n", o.task.c_str(), o.mode.c_str(),
              o.quality.c_str(), o.replay_ratio > 0 ? std::to_string(o.replay_ratio).c_str() : "off",
              machine_line().c_str());
  if (!results.empty()) std::printf("\n| actors | agent steps/s | frames/s | env steps/s | updates/s | policy lag (updates) | per actor frames/s | scaling | update in the system (median) | alone | ratio |\n");
  if (!results.empty()) std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const auto& r : results) {
    std::string per;
    for (double f : r.actor_frames_per_s) per += (per.empty() ? "" : " / ") + std::to_string(static_cast<int>(f + 0.5));
    std::printf("| %d | %.1f | %.1f | %.1f | %.3f | %.2f | %s | %.2f× | %.1f ms (%zu updates) | %.1f ms | %.2f× |\n",
                r.actors, r.agent_steps_per_s, r.frames_per_s, r.env_steps_per_s, r.updates_per_s,
                r.policy_lag_updates, per.c_str(),
                results[0].agent_steps_per_s > 0 ? r.agent_steps_per_s / results[0].agent_steps_per_s : 0.0,
                r.system_update_ms, r.updates_timed, st.update_ms,
                st.update_ms > 0 ? r.system_update_ms / st.update_ms : 0.0);
  }
  std::printf("\nstages alone (this process, one thread except the update):\n");
  std::printf("| physics (agent steps/s) | render (frames/s) | inference b1 (/s) | lane insert (/s) | learner update (/s) | one actor's ceiling (steps/s) |\n");
  std::printf("|---|---|---|---|---|---|\n");
  std::printf("| %.0f | %.1f | %.0f | %.0f | %.3f (%.0f ms) | %.1f |\n", st.physics_agent_steps_per_s, st.render_fps,
              st.infer_per_s, st.insert_per_s, st.updates_per_s, st.update_ms, serial);
}

}  // namespace

void add_system_command(CLI::App& app) {
  auto opts = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("system", "the whole pipeline (rcac-launch at a replay ratio) per actor count, and each stage alone");
  cmd->add_option("--actors", opts->actors, "comma-separated actor counts, e.g. 1,2");
  cmd->add_option("--seconds", opts->seconds, "measured seconds per actor count (after the warm-up)");
  cmd->add_option("--warmup", opts->warmup, "seconds after the first update before measuring (default max(5, seconds/4))");
  cmd->add_option("--quality", opts->quality, "render quality: dmc | fast")->check(CLI::IsMember({"dmc", "fast"}));
  cmd->add_option("--task", opts->task, "DMC task");
  cmd->add_option("--mode", opts->mode, "rcac | sac_ae | state");
  cmd->add_option("--replay-ratio", opts->replay_ratio, "updates per agent step, as a run's replay_ratio (0 = off)")
      ->check(CLI::Range(0.0, 1000.0));
  cmd->add_option("--set", opts->sets, "key=value passed to the run's configuration (repeatable)");
  cmd->add_flag("--json", opts->json, "print a JSON list, one object per actor count");
  cmd->add_flag("--stages-only", opts->stages_only, "measure only the stages alone (no processes)");
  cmd->callback([opts] { run(*opts); });
}

}  // namespace rcac::bench
