// launch_test.cpp — rcac-launch, rcac-actor, rcac-learner and rcac-inspect as real processes on real segments,
// with a tiny pixel configuration: a run that acts, learns, evaluates, checkpoints and stops cleanly on SIGINT;
// a SIGKILLed actor restarted with no torn sample reaching the learner (checksums on); a SIGKILLed learner that
// stops the run and a --resume that continues from its checkpoint; the inspector's snapshot against the run's
// real processes; the refusals (live run, used directory, bad key, stale segments, foreign or finished runs).
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <signal.h>
#include <sys/mman.h>
#include <unistd.h>

#include <array>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include "ipc/control.h"
#include "ipc/replay.h"
#include "learner/checkpoint.h"
#include "tests/tools/launch/live_run.h"
#include "tests/tools/run_command.h"

namespace rcac {
namespace {

namespace fs = std::filesystem;
using testing::run_command;
using testing::spawn_process;
using testing::wait_exit;
using testing::wait_until;
using testing::attach_live;
using testing::csv_rows;
using testing::find_run;
using testing::kTiny;
using testing::LiveRun;
using testing::run_segments_gone;
using testing::slurp;



std::string fresh_dir(const std::string& name) {
  const std::string d = ::testing::TempDir() + "/launch_" + name + "_" + std::to_string(::getpid());
  fs::remove_all(d);
  return d;
}

pid_t launch(const std::string& dir, std::vector<std::string> extra, const std::string& out, bool own_group = false) {
  std::vector<std::string> argv = {RCAC_LAUNCH_BIN, "--actors", "2", "--run-dir", dir, "--quiet"};
  argv.insert(argv.end(), kTiny.begin(), kTiny.end());
  argv.insert(argv.end(), extra.begin(), extra.end());
  return spawn_process(argv, out, own_group);
}





int64_t parent_pid(int64_t pid) {
  const std::string s = slurp("/proc/" + std::to_string(pid) + "/stat");
  std::istringstream in(s.substr(s.rfind(')') + 2));
  std::string state;
  int64_t ppid = 0;
  in >> state >> ppid;
  return ppid;
}


TEST(Launch, ARunActsLearnsEvaluatesCheckpointsAndStopsCleanlyOnSigint) {
  const std::string dir = fresh_dir("e2e");
  const pid_t pid = launch(dir, {"--set", "eval_video=true"}, dir + ".out");
  LiveRun run = attach_live(dir);
  ASSERT_NE(run.control, nullptr);
  ASSERT_TRUE(wait_until([&] {
    return run.b().updates.load() >= 200 && run.control->evals().size() >= 2 && !learner::list_checkpoints(dir).empty();
  }, 120)) << slurp(dir + "/launch.log") << slurp(dir + "/learner.log");
  for (int lane = 0; lane < 2; ++lane) {
    const ipc::ProcessSlot* a = run.proc(ipc::Role::kActor, lane);
    ASSERT_NE(a, nullptr) << "actor of lane " << lane;
    EXPECT_GT(a->steps.load(), 0u);
    EXPECT_GT(a->weight_version.load(), 0u) << "actors act with published weights after init_steps";
    EXPECT_EQ(parent_pid(a->pid.load()), pid) << "actors are the launcher's children";
  }
  EXPECT_LE(run.b().updates.load(), run.b().agent_steps.load() + 8) << "the replay ratio (1) holds";

  // A second launcher for the same directory is refused while the run is live, by the folder's lock, naming the
  // launcher that holds it; nothing of the folder is touched.
  const auto second = run_command(std::string(RCAC_LAUNCH_BIN) + " --resume " + dir + " 2>&1");
  EXPECT_EQ(second.status, 2);
  EXPECT_NE(second.out.find("is in use by pid " + std::to_string(pid) + " on host "), std::string::npos) << second.out;
  EXPECT_NE(second.out.find("(rcac-launch, since "), std::string::npos) << second.out;

  // The inspector's snapshot is the run's real processes and counters.
  const uint64_t steps_before = run.b().agent_steps.load();
  const auto ins = run_command(std::string(RCAC_INSPECT_BIN) + " " + run.id + " --json --interval 0.3");
  ASSERT_EQ(ins.status, 0) << ins.out;
  const auto j = nlohmann::json::parse(ins.out);
  std::map<std::string, int> roles;
  for (const auto& p : j["processes"]) {
    roles[p["role"].get<std::string>()]++;
    EXPECT_EQ(kill(static_cast<pid_t>(p["pid"].get<int64_t>()), 0), 0) << "pid " << p["pid"] << " is a live process";
    EXPECT_LT(p["heartbeat_age_s"].get<double>(), 5.0);
  }
  EXPECT_EQ(roles["launcher"], 1);
  EXPECT_EQ(roles["learner"], 1);
  EXPECT_EQ(roles["actor"], 2);
  EXPECT_EQ(roles["evaluator"], 1);
  for (const auto& p : j["processes"]) {
    if (p["role"] == "launcher") {
      EXPECT_EQ(p["pid"].get<int64_t>(), pid);
    }
  }
  EXPECT_GE(j["agent_steps"].get<uint64_t>(), steps_before);
  EXPECT_LE(j["agent_steps"].get<uint64_t>(), run.b().agent_steps.load());
  EXPECT_EQ(j["lanes"].size(), 2u);
  EXPECT_GT(j["rates"]["agent_steps_per_s"].get<double>(), 0.0);
  EXPECT_GE(j["evaluations"].size(), 2u);
  EXPECT_EQ(j["evaluations"][0]["returns"].size(), 2u) << "eval_episodes=2";
  EXPECT_EQ(j["task"], "cartpole_swingup");
  // The run's folder names the run as well as its id does.
  const auto by_dir = run_command(std::string(RCAC_INSPECT_BIN) + " " + dir + " --json --interval 0.1");
  ASSERT_EQ(by_dir.status, 0) << by_dir.out;
  EXPECT_EQ(nlohmann::json::parse(by_dir.out)["run_id"], run.id);
  // The learner's curiosity diagnostics: a row per evaluation point, the latest one in the inspector's view.
  EXPECT_GE(csv_rows(dir + "/diagnostics.csv"), 2) << slurp(dir + "/learner.log");
  ASSERT_TRUE(j["diagnostics"].is_object()) << ins.out;
  EXPECT_GT(j["diagnostics"]["coverage"].get<double>(), 0.0);
  EXPECT_GT(j["diagnostics"]["probe_error"].get<double>(), 0.0);
  EXPECT_GT(j["diagnostics"]["transitions"].get<double>(), 0.0);
  // Frames and reconstructions.
  const auto fr = run_command(std::string(RCAC_INSPECT_BIN) + " " + run.id + " --frames " + dir + "/frames");
  EXPECT_EQ(fr.status, 0) << fr.out;
  EXPECT_TRUE(fs::exists(dir + "/frames/actor-0.png") && fs::exists(dir + "/frames/actor-1.png"));
  EXPECT_TRUE(fs::exists(dir + "/frames/gallery.png")) << fr.out;
  EXPECT_EQ(csv_rows(dir + "/frames/gallery.csv"), 8);

  const std::string id = run.id;
  run.control.reset();
  kill(pid, SIGINT);
  EXPECT_EQ(wait_exit(pid, 90), 0) << slurp(dir + "/launch.log");
  EXPECT_TRUE(run_segments_gone(id));
  EXPECT_NE(slurp(dir + "/learner.log").find("checkpoint (stop)"), std::string::npos);
  EXPECT_NE(slurp(dir + "/launch.log").find("segments removed"), std::string::npos);
  EXPECT_NE(slurp(dir + "/launch.log").find("continue the run with: rcac-launch --resume " + fs::absolute(dir).lexically_normal().string()), std::string::npos)
      << "the stop summary gives the resume command";
  EXPECT_GE(csv_rows(dir + "/eval.csv"), 2);
  EXPECT_GE(csv_rows(dir + "/train.csv"), 10);
  // Each evaluation is stamped when its weights were made: the untrained policy at 0 env steps and 0 updates (it
  // was stamped 808 = the warm-up's end, when the evaluation ran), the next at or after its due point (1 000), with
  // no more updates than the schedule allowed by then (the burst of 100 + one per agent step after the warm-up).
  {
    std::istringstream csv(slurp(dir + "/eval.csv"));
    std::string line;
    std::getline(csv, line);
    std::vector<std::array<int64_t, 3>> rows;
    while (std::getline(csv, line)) {
      std::array<int64_t, 3> r{};
      std::istringstream cells(line);
      std::string cell;
      for (auto& v : r) std::getline(cells, cell, ','), v = std::stoll(cell);
      rows.push_back(r);
    }
    ASSERT_GE(rows.size(), 2u);
    EXPECT_EQ(rows[0], (std::array<int64_t, 3>{0, 0, 0})) << slurp(dir + "/eval.csv");
    EXPECT_GE(rows[1][0], 1000) << slurp(dir + "/eval.csv");
    EXPECT_EQ(rows[1][0], rows[1][1] * 8);
    EXPECT_LE(rows[1][2], 100 + (rows[1][1] - 100)) << slurp(dir + "/eval.csv");
  }
  // The first evaluation's video (named for its env steps, the untrained weights' 0): the reset's frame and one per
  // agent step of episode 0 (125 for cartpole).
  std::vector<std::string> videos;
  for (const auto& e : fs::directory_iterator(dir + "/video"))
    if (e.is_directory()) videos.push_back(e.path().string());
  ASSERT_FALSE(videos.empty());
  std::sort(videos.begin(), videos.end(), [](const std::string& a, const std::string& b) {
    return std::stoll(a.substr(a.rfind('-') + 1)) < std::stoll(b.substr(b.rfind('-') + 1));
  });
  EXPECT_EQ(fs::path(videos[0]).filename(), "eval-0");
  EXPECT_TRUE(fs::exists(videos[0] + "/frame-00000.png"));
  EXPECT_TRUE(fs::exists(videos[0] + "/frame-00125.png"));
  EXPECT_FALSE(fs::exists(videos[0] + "/frame-00126.png"));
  // tools/setup.sh installs ffmpeg: a run that asks for videos gets mp4s.
  ASSERT_TRUE(fs::exists(videos[0] + ".mp4")) << slurp(dir + "/evaluator.log");
  EXPECT_GT(fs::file_size(videos[0] + ".mp4"), 0u) << slurp(dir + "/evaluator.log");

  const auto after = run_command(std::string(RCAC_INSPECT_BIN) + " " + id + " --once 2>&1");
  EXPECT_EQ(after.status, 1);
  EXPECT_NE(after.out.find("no live run"), std::string::npos) << after.out;
  const auto after_dir = run_command(std::string(RCAC_INSPECT_BIN) + " " + dir + " --once 2>&1");
  EXPECT_EQ(after_dir.status, 1);
  EXPECT_NE(after_dir.out.find("no live run in " + dir), std::string::npos) << after_dir.out;
  EXPECT_NE(after_dir.out.find("rcac-launch --resume " + dir), std::string::npos) << after_dir.out;
  const auto again = run_command(std::string(RCAC_LAUNCH_BIN) + " --run-dir " + dir + " 2>&1");
  EXPECT_EQ(again.status, 2);
  EXPECT_NE(again.out.find("already holds a run"), std::string::npos) << again.out;
}

// Ctrl-C in a terminal: SIGINT reaches the launcher and every child at once; a closed terminal or a dropped ssh
// connection does the same with SIGHUP. Children ending on it are part of the stop — none is restarted, the
// learner's exit is not a failure, it writes its stop checkpoint — and the run ends with exit 0.
class LaunchGroupSignal : public ::testing::TestWithParam<int> {};

TEST_P(LaunchGroupSignal, StopsTheRunCleanly) {
  const int sig = GetParam();
  const std::string name = std::string("SIG") + sigabbrev_np(sig);
  const std::string dir = fresh_dir("group-" + name);
  const pid_t pid = launch(dir, {"--set", "eval_every=100000"}, dir + ".out", true);
  LiveRun run = attach_live(dir);
  ASSERT_NE(run.control, nullptr);
  ASSERT_TRUE(wait_until([&] { return run.b().updates.load() >= 100; }, 120));
  const std::string id = run.id;
  run.control.reset();
  ASSERT_EQ(kill(-pid, sig), 0);
  EXPECT_EQ(wait_exit(pid, 90), 0) << slurp(dir + "/launch.log");
  EXPECT_TRUE(run_segments_gone(id));
  const std::string log = slurp(dir + "/launch.log");
  EXPECT_EQ(log.find("restarting"), std::string::npos) << log;
  EXPECT_NE(log.find("stopped by " + name), std::string::npos) << log;
  EXPECT_NE(slurp(dir + "/learner.log").find("checkpoint (stop)"), std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(Signals, LaunchGroupSignal, ::testing::Values(SIGINT, SIGHUP),
                         [](const auto& info) { return std::string(sigabbrev_np(info.param)); });

// The env steps (first column) of every row of a CSV file.
std::vector<int64_t> steps_column(const std::string& path) {
  std::istringstream in(slurp(path));
  std::string line;
  std::vector<int64_t> v;
  std::getline(in, line);
  while (std::getline(in, line)) v.push_back(std::stoll(line.substr(0, line.find(','))));
  return v;
}

// A run whose length (2 600 env steps) is not a multiple of eval_every (1 000) ends with an evaluation and a
// diagnostics row at its end (the actors may overshoot it by a step each: 8 env steps), and the launcher waits for
// them. Before it, rows are on the grid as the evaluator caught up with it (a fast run may skip a point).
TEST(Launch, ARunEndsWithAnEvaluationAtItsEnd) {
  const std::string dir = fresh_dir("end");
  const pid_t pid = launch(dir, {"--set", "num_env_steps=2600"}, dir + ".out");
  ASSERT_EQ(wait_exit(pid, 180), 0) << slurp(dir + ".out") << slurp(dir + "/evaluator.log");
  for (const char* f : {"/eval.csv", "/diagnostics.csv"}) {
    const std::vector<int64_t> v = steps_column(dir + f);
    ASSERT_GE(v.size(), 2u) << f << "\n" << slurp(dir + f);
    EXPECT_GE(v.back(), 2600) << f << "\n" << slurp(dir + f);
    EXPECT_LE(v.back(), 2616) << f << "\n" << slurp(dir + f);
    EXPECT_LT(v[v.size() - 2], 2600) << f << "\n" << slurp(dir + f);  // one row at the end, not two
  }
}

TEST(Launch, AKilledActorIsRestartedAndNoTornSampleReachesTheLearner) {
  const std::string dir = fresh_dir("killactor");
  const pid_t pid = launch(dir, {"--set", "replay_checksums=true", "--set", "eval_every=100000"}, dir + ".out");
  LiveRun run = attach_live(dir);
  ASSERT_NE(run.control, nullptr);
  ASSERT_TRUE(wait_until([&] { return run.b().updates.load() >= 150 && run.proc(ipc::Role::kActor, 0); }, 120));
  ipc::Replay replay = ipc::Replay::attach_any(run.id, 0, ipc::Access::kReadOnly);
  for (int round = 1; round <= 2; ++round) {  // killed twice: restarts 1 and 2
    const ipc::ProcessSlot* a = run.proc(ipc::Role::kActor, 0);
    ASSERT_NE(a, nullptr);
    const int64_t victim = a->pid.load();
    const uint64_t committed = replay.committed(0), updates = run.b().updates.load();
    ASSERT_EQ(kill(static_cast<pid_t>(victim), SIGKILL), 0);
    ASSERT_TRUE(wait_until([&] {
      const ipc::ProcessSlot* n = run.proc(ipc::Role::kActor, 0);
      return n && n->pid.load() != victim && n->restarts.load() == static_cast<uint32_t>(round);
    }, 60)) << "lane 0's actor was not restarted (round " << round << ")\n" << slurp(dir + "/launch.log");
    EXPECT_GE(replay.committed(0), committed) << "the lane keeps every committed transition";
    ASSERT_TRUE(wait_until([&] {
      return replay.committed(0) > committed + 50 && run.b().updates.load() > updates + 100;
    }, 120)) << "training did not go on";
  }
  EXPECT_EQ(run.b().learner.checksum_failures.load(), 0u);
  EXPECT_NE(replay.header().flags & ipc::kReplayChecksums, 0u);
  run.control.reset();
  kill(pid, SIGTERM);
  EXPECT_EQ(wait_exit(pid, 90), 0);
  const std::string log = slurp(dir + "/launch.log");
  EXPECT_NE(log.find("actor-0 killed by signal SIGKILL"), std::string::npos) << log;
  EXPECT_NE(log.find("restart 2 of 5"), std::string::npos) << log;
  EXPECT_EQ(slurp(dir + "/learner.log").find("failed their checksum"), std::string::npos);
}

TEST(Launch, AnActorThatKeepsDyingStopsTheRunAfterItsRestartLimit) {
  const std::string dir = fresh_dir("restartlimit");
  const pid_t pid = launch(dir, {"--set", "actor_restarts=1", "--set", "eval_every=100000"}, dir + ".out");
  LiveRun run = attach_live(dir);
  ASSERT_NE(run.control, nullptr);
  for (int round = 0; round < 2; ++round) {
    int64_t victim = 0;
    ASSERT_TRUE(wait_until([&] {
      const ipc::ProcessSlot* a = run.proc(ipc::Role::kActor, 1);
      return a && a->restarts.load() == static_cast<uint32_t>(round) && (victim = a->pid.load()) != 0;
    }, 60));
    kill(static_cast<pid_t>(victim), SIGKILL);
  }
  const std::string id = run.id;
  run.control.reset();
  EXPECT_EQ(wait_exit(pid, 90), 1);
  EXPECT_TRUE(run_segments_gone(id));
  const std::string log = slurp(dir + "/launch.log");
  EXPECT_NE(log.find("actor-1 killed by signal SIGKILL and was restarted 1 times already"), std::string::npos) << log;
  EXPECT_NE(slurp(dir + "/learner.log").find("checkpoint (stop)"), std::string::npos) << "the learner still checkpoints";
}

TEST(Launch, AKilledLearnerStopsTheRunAndResumeContinuesFromItsCheckpoint) {
  const std::string dir = fresh_dir("killlearner");
  const pid_t pid = launch(dir, {}, dir + ".out");
  LiveRun run = attach_live(dir);
  ASSERT_NE(run.control, nullptr);
  ASSERT_TRUE(wait_until([&] { return run.b().updates.load() >= 300 && learner::list_checkpoints(dir).size() >= 1; }, 120));
  const ipc::ProcessSlot* l = run.proc(ipc::Role::kLearner);
  ASSERT_NE(l, nullptr);
  const std::string id = run.id;
  kill(static_cast<pid_t>(l->pid.load()), SIGKILL);
  run.control.reset();
  EXPECT_EQ(wait_exit(pid, 90), 1);
  EXPECT_TRUE(run_segments_gone(id));
  const std::string log = slurp(dir + "/launch.log");
  EXPECT_NE(log.find("the learner killed by signal SIGKILL"), std::string::npos) << log;
  EXPECT_NE(log.find("rcac-launch --resume " + fs::absolute(dir).lexically_normal().string()), std::string::npos) << log;
  const auto ckpts = learner::list_checkpoints(dir);
  ASSERT_FALSE(ckpts.empty());
  const std::string newest = ckpts.front();  // newest first
  const int64_t at = std::stoll(fs::path(newest).stem().string().substr(5));

  // A stale segment of another crashed run.
  const std::string stale = "stale-" + std::to_string(::getpid());
  const pid_t child = fork();
  if (child == 0) {
    ipc::ControlConfig cc;
    cc.run_id = stale;
    ipc::Control::create(cc);
    _exit(0);  // leaves the segment behind, like a SIGKILLed launcher
  }
  ASSERT_EQ(wait_exit(child, 30), 0);

  // Stopped once it has trained past the checkpoint, not after a fixed time (a slow build may still be starting).
  const pid_t again = spawn_process({RCAC_LAUNCH_BIN, "--resume", dir, "--quiet"}, dir + ".out2");
  {
    LiveRun resumed = attach_live(dir);
    ASSERT_NE(resumed.control, nullptr);
    EXPECT_TRUE(wait_until([&] { return resumed.b().updates.load() > static_cast<uint64_t>(at) + 10; }, 120));
  }
  kill(again, SIGINT);
  EXPECT_EQ(wait_exit(again, 120), 0) << slurp(dir + "/launch.log");
  const std::string llog = slurp(dir + "/learner.log");
  EXPECT_NE(llog.find("resumed learner from " + newest + " (update " + std::to_string(at) + ")"), std::string::npos) << llog;
  const auto after = learner::list_checkpoints(dir);
  ASSERT_FALSE(after.empty());
  EXPECT_GT(std::stoll(fs::path(after.front()).stem().string().substr(5)), at) << "training continued";
  // Another run's stale segment is reported, not removed (it is not this launcher's); rcac-inspect --clean removes it.
  EXPECT_NE(slurp(dir + "/launch.log").find("run " + stale + " left stale segments"), std::string::npos);
  EXPECT_FALSE(run_segments_gone(stale));
  const auto cl = run_command(std::string(RCAC_INSPECT_BIN) + " --clean " + stale);
  EXPECT_EQ(cl.status, 0);
  EXPECT_NE(cl.out.find("removed rcac." + stale + ".control"), std::string::npos) << cl.out;
  EXPECT_TRUE(run_segments_gone(stale));
  // train.csv: every row once, in order (rows past the checkpoint were dropped before the resume).
  std::istringstream csv(slurp(dir + "/train.csv"));
  std::string line;
  std::getline(csv, line);
  int64_t prev = -1;
  while (std::getline(csv, line)) {
    const int64_t u = std::stoll(line.substr(0, line.find(',')));
    EXPECT_GT(u, prev) << "train.csv row " << line;
    prev = u;
  }
}

TEST(Launch, AResumeWithCheckpointReplayRestoresTheReplayAndNeedsNoRefill) {
  const std::string dir = fresh_dir("replayresume");
  // Stopped once it has collected, not after a fixed time (a slow build, ASan, may not have stepped in seconds).
  const pid_t first = launch(dir, {"--set", "checkpoint_replay=true"}, dir + ".out");
  {
    LiveRun live = attach_live(dir);
    ASSERT_NE(live.control, nullptr);
    ASSERT_TRUE(wait_until([&] { return live.b().agent_steps.load() >= 150; }, 120)) << slurp(dir + "/launch.log");
  }
  kill(first, SIGINT);
  ASSERT_EQ(wait_exit(first, 90), 0) << slurp(dir + "/launch.log");
  const auto ckpts = learner::list_checkpoints(dir);
  ASSERT_FALSE(ckpts.empty());
  const uint64_t at = std::stoull(fs::path(ckpts.front()).stem().string().substr(5));
  const pid_t again = spawn_process({RCAC_LAUNCH_BIN, "--resume", dir, "--seconds", "4", "--quiet"}, dir + ".out2");
  LiveRun run = attach_live(dir);
  ASSERT_NE(run.control, nullptr);
  EXPECT_EQ(run.b().origin_updates, at) << "the schedule starts at the checkpoint's update";
  EXPECT_EQ(run.b().refill_steps, 0u) << "the replay came back: no refill";
  ipc::Replay replay = ipc::Replay::attach_any(run.id, 0, ipc::Access::kReadOnly);
  // Every agent step of the first run is in the lanes (plus first-of-episode slots); an empty replay could only
  // have gained the limiter's slack since.
  EXPECT_GT(run.b().origin_steps, 0u);
  EXPECT_GE(replay.committed(0) + replay.committed(1), run.b().origin_steps) << "the lanes hold the first run's transitions";
  run.control.reset();
  EXPECT_EQ(wait_exit(again, 90), 0);
  EXPECT_NE(slurp(dir + "/launch.log").find("replay restored from the checkpoint"), std::string::npos);
}

// Stopped inside its init burst, a resumed launch does the rest of the burst before the ratio goes on, as the
// uninterrupted run would: the learner reaches init_steps updates with the actors still at the warm-up's end (+ the
// limiter's slack). Before the fix the resume set the burst to 0, so the rest of it went at one update per agent
// step (update 137 at agent step 1 020 … update 173 at 1 056 in the report).
TEST(Launch, AResumeInsideTheInitBurstDoesTheRestOfTheBurstAtOnce) {
  const std::string dir = fresh_dir("burstresume");
  // Updates of ~10 ms in Release (image 32, batch 128; 84² would be slower still): a 600-update burst lasts seconds,
  // long enough to stop inside. Under AddressSanitizer (Debug) those take ~4 s each, so there the networks stay at
  // the tiny sizes, whose updates take tens of milliseconds: the same seconds of burst.
#if defined(__SANITIZE_ADDRESS__)
  const std::vector<std::string> sizes = {"--set", "init_steps=600", "--set", "checkpoint_replay=true",
                                          "--set", "eval_every=100000"};
#else
  const std::vector<std::string> sizes = {"--set", "init_steps=600", "--set", "image_size=32", "--set",
                                          "batch_size=128", "--set", "checkpoint_replay=true",
                                          "--set", "eval_every=100000"};
#endif
  const pid_t first = launch(dir, sizes, dir + ".out");
  {
    LiveRun live = attach_live(dir);
    ASSERT_NE(live.control, nullptr);
    ASSERT_TRUE(wait_until([&] { return live.b().updates.load() >= 20; }, 180)) << slurp(dir + "/launch.log");
    // The inspector says where the schedule is (the actors wait by design), not just 0 agent steps/s.
    const auto ins = run_command(std::string(RCAC_INSPECT_BIN) + " " + live.id + " --json --interval 0.3");
    ASSERT_EQ(ins.status, 0) << ins.out;
    const auto j = nlohmann::json::parse(ins.out);
    if (j["updates"].get<uint64_t>() < 600) {
      EXPECT_EQ(j["schedule"]["phase"], "init burst") << ins.out;
      EXPECT_EQ(j["schedule"]["total"], 600u);
      EXPECT_GE(j["schedule"]["done"].get<uint64_t>(), 20u);
      for (const auto& p : j["processes"]) {
        if (p["role"] == "actor") {
          EXPECT_EQ(p["status"], "waiting") << ins.out;
        }
      }
    }
    const auto text = run_command(std::string(RCAC_INSPECT_BIN) + " " + live.id + " --once");
    if (live.b().updates.load() < 590) {
      EXPECT_NE(text.out.find("init burst "), std::string::npos) << text.out;
    }
  }
  kill(first, SIGINT);
  ASSERT_EQ(wait_exit(first, 120), 0) << slurp(dir + "/launch.log");
  const auto ckpts = learner::list_checkpoints(dir);
  ASSERT_FALSE(ckpts.empty());
  const uint64_t at = std::stoull(fs::path(ckpts.front()).stem().string().substr(5));
  ASSERT_LT(at, 600u) << "the stop came after the burst: the test needs a longer one";
  const pid_t again = spawn_process({RCAC_LAUNCH_BIN, "--resume", dir, "--quiet"}, dir + ".out2");
  uint64_t origin_steps = 0;
  {
    LiveRun run = attach_live(dir);
    ASSERT_NE(run.control, nullptr);
    origin_steps = run.b().origin_steps;
    EXPECT_EQ(run.b().origin_updates, at);
    EXPECT_EQ(run.b().refill_steps, 0u);
    // What the uninterrupted schedule allowed at the checkpoint's agent steps (the burst, and one per step the
    // actors took past the warm-up within the limiter's slack), less the updates done.
    EXPECT_EQ(run.b().burst_updates, 600u + (origin_steps - std::min<uint64_t>(origin_steps, 600)) - at)
        << "the rest of the burst";
    EXPECT_TRUE(wait_until([&] { return run.b().updates.load() >= 620; }, 300)) << slurp(dir + "/learner.log");
  }
  kill(again, SIGINT);
  EXPECT_EQ(wait_exit(again, 120), 0) << slurp(dir + "/launch.log");
  EXPECT_LE(origin_steps, 600u + 16u);  // the warm-up and the slack (two actors may race it by one)
  // train.csv (a row every 10 updates): the row at the burst's end was written with the actors where the warm-up
  // left them (+ the slack); one update per agent step would put it about 600 − at agent steps later.
  std::istringstream csv(slurp(dir + "/train.csv"));
  std::string line;
  std::getline(csv, line);
  bool seen = false;
  while (std::getline(csv, line)) {
    std::vector<int64_t> v;
    std::istringstream row(line);
    for (std::string cell; v.size() < 3 && std::getline(row, cell, ',');) v.push_back(std::stoll(cell));
    if (v[0] >= 590 && v[0] <= 600) {
      EXPECT_LE(v[2], static_cast<int64_t>(origin_steps) + 16) << line;  // the slack (8), two actors racing it
      seen = true;
    }
  }
  EXPECT_TRUE(seen) << "train.csv has no row at the burst's end";
}

// A SIGKILLed launcher: its children get SIGTERM from the kernel (PR_SET_PDEATHSIG), the learner still writes its
// final checkpoint, the segments are left stale, and the next launch reports and removes them and resumes.
TEST(Launch, ASigkilledLauncherStillLeavesACheckpointAndItsStaleSegmentsAreCleaned) {
  const std::string dir = fresh_dir("killlauncher");
  const pid_t pid = launch(dir, {"--set", "eval_every=100000"}, dir + ".out");
  LiveRun run = attach_live(dir);
  ASSERT_NE(run.control, nullptr);
  ASSERT_TRUE(wait_until([&] { return run.b().updates.load() >= 100; }, 120));
  // The learner, two actors and the evaluator; under load the evaluator may claim its slot after 100 updates.
  std::vector<int64_t> children;
  auto list_children = [&] {
    children.clear();
    for (const auto& p : run.b().procs)
      if (p.pid.load() != 0 && p.role.load() != static_cast<uint32_t>(ipc::Role::kLauncher))
        children.push_back(p.pid.load());
    return children.size() == 4u;
  };
  ASSERT_TRUE(wait_until(list_children, 60)) << children.size() << " children registered";
  const std::string id = run.id;
  run.control.reset();
  kill(pid, SIGKILL);
  EXPECT_EQ(wait_exit(pid, 30), 128 + SIGKILL);
  EXPECT_TRUE(wait_until([&] {
    for (int64_t c : children)
      if (kill(static_cast<pid_t>(c), 0) == 0) return false;
    return true;
  }, 60)) << "the children outlive their launcher";
  EXPECT_NE(slurp(dir + "/learner.log").find("checkpoint (stop)"), std::string::npos);
  EXPECT_FALSE(run_segments_gone(id)) << "a SIGKILLed launcher cannot remove its segments";
  const pid_t again = spawn_process({RCAC_LAUNCH_BIN, "--resume", dir, "--seconds", "3", "--quiet"}, dir + ".out2");
  EXPECT_EQ(wait_exit(again, 120), 0) << slurp(dir + "/launch.log");
  EXPECT_NE(slurp(dir + "/launch.log").find("removed the stale control segment of run " + id), std::string::npos);
  EXPECT_TRUE(run_segments_gone(id));
}

TEST(Launch, BadInputIsRefusedWithAClearMessage) {
  const std::string dir = fresh_dir("bad");
  auto r = run_command(std::string(RCAC_LAUNCH_BIN) + " --run-dir " + dir + " --set critic_lrr=1 2>&1");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("did you mean 'critic_lr'"), std::string::npos) << r.out;
  r = run_command(std::string(RCAC_LAUNCH_BIN) + " --run-dir " + dir + " --task walker_walk 2>&1");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("cartpole_swingup"), std::string::npos) << "lists the known tasks: " << r.out;
  r = run_command(std::string(RCAC_LAUNCH_BIN) + " --resume " + dir + "-none 2>&1");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("does not exist"), std::string::npos) << r.out;
  // Out-of-range values and unknown flags: CLI11's message, the documented status 2 (not CLI11's 105–114).
  r = run_command(std::string(RCAC_LAUNCH_BIN) + " --run-dir " + dir + " --actors 0 2>&1");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--actors"), std::string::npos) << r.out;
  r = run_command(std::string(RCAC_LAUNCH_BIN) + " --run-dir " + dir + " --seed -3 2>&1");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--seed"), std::string::npos) << r.out;
  r = run_command(std::string(RCAC_LAUNCH_BIN) + " --run-dir " + dir + " --actorz 2 2>&1");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--actorz"), std::string::npos) << r.out;
  // One of srun's tasks without an MPI rank (plain `srun -n 2`, no --mpi=pmix): refused, naming the flag.
  r = run_command("env -u PMIX_RANK -u PMI_RANK SLURM_STEP_NUM_TASKS=2 SLURM_PROCID=1 " + std::string(RCAC_LAUNCH_BIN) +
                  " --run-dir " + dir + " 2>&1");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("srun --mpi=pmix"), std::string::npos) << r.out;
  r = run_command(std::string(RCAC_LAUNCH_BIN) + " --help 2>&1");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_FALSE(fs::exists(dir));
}

TEST(Inspect, ForeignAndMissingRunsGiveClearErrors) {
  const std::string foreign = "foreign-" + std::to_string(::getpid());
  const std::string path = "/dev/shm/rcac." + foreign + ".control";
  { std::ofstream(path) << std::string(4096, 'x'); }
  auto r = run_command(std::string(RCAC_INSPECT_BIN) + " " + foreign + " --once 2>&1");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("not an rcac"), std::string::npos) << r.out;
  fs::remove(path);
  r = run_command(std::string(RCAC_INSPECT_BIN) + " no-such-run --json 2>&1");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("no live run 'no-such-run'"), std::string::npos) << r.out;
  r = run_command(std::string(RCAC_INSPECT_BIN) + " --list 2>&1");
  EXPECT_EQ(r.status, 0);
}

}  // namespace
}  // namespace rcac
