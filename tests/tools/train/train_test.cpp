// train_test.cpp — rcac-train as a user runs it (real child processes, real MuJoCo, OSMesa and shared memory) on
// tiny networks: a checkpoint resume that continues bit-identically in the default configuration (the replay kept
// beside the newest checkpoint; one replay file left), a resume whose replay is gone, refusal of a conflicting
// config, of a corrupt checkpoint and of an existing run directory, a clean stop on SIGINT/SIGTERM/SIGHUP and after
// its console pipe closed, and the CSVs' columns.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/run_folder_lock.h"
#include "learner/checkpoint.h"
#include "tests/tools/run_command.h"

namespace rcac {
namespace {

namespace fs = std::filesystem;

using Result = testing::CommandResult;

Result run(const std::string& args) {
  return testing::run_command("OMP_NUM_THREADS=1 " + std::string(RCAC_TRAIN_BIN) + " " + args + " 2>&1");
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// train.csv without its last column (update_ms: wall time).
std::string without_timing(const std::string& csv) {
  std::stringstream in(csv), out;
  std::string line;
  while (std::getline(in, line)) out << line.substr(0, line.rfind(',')) << "\n";
  return out.str();
}

// Named for this process too: two suites (release and ASan) running at once must not share a run directory.
std::string fresh(const std::string& name) {
  const std::string d = ::testing::TempDir() + "/" + name + "-" + std::to_string(::getpid());
  fs::remove_all(d);
  return d;
}

// Cartpole (125 agent steps per episode), 32×32 frames without shadows, tiny networks.
const std::string kTiny =
    " --task cartpole_swingup --seed 5 --set image_size=32 --set render_quality=fast --set hidden_dim=32"
    " --set feature_dim=8 --set num_filters=8 --set batch_size=8 --set replay_capacity=1000 --set init_steps=40"
    " --set eval_every=1000 --set eval_episodes=2 --set train_log_every=10";  // checkpoint_replay: its default

TEST(Train, ResumedRunContinuesBitIdenticallyToAnUninterruptedOne) {
  for (const std::string mode : {"rcac", "state"}) {
    const std::string a = fresh("train_a_" + mode), b = fresh("train_b_" + mode);
    const Result ra = run("--mode " + mode + " --run-dir " + a + kTiny + " --set num_env_steps=3000 --quiet");
    ASSERT_EQ(ra.status, 0) << ra.out;
    const Result rb1 = run("--mode " + mode + " --run-dir " + b + kTiny + " --set num_env_steps=1000 --quiet");
    ASSERT_EQ(rb1.status, 0) << rb1.out;
    const Result rb2 = run("--resume " + b + " --set num_env_steps=3000 --quiet");
    ASSERT_EQ(rb2.status, 0) << rb2.out;
    EXPECT_NE(slurp(b + "/train.log").find("resumed from"), std::string::npos);
    EXPECT_EQ(slurp(a + "/eval.csv"), slurp(b + "/eval.csv")) << mode;
    EXPECT_EQ(without_timing(slurp(a + "/train.csv")), without_timing(slurp(b + "/train.csv"))) << mode;
    const auto ca = learner::list_checkpoints(a), cb = learner::list_checkpoints(b);
    ASSERT_FALSE(ca.empty());
    ASSERT_FALSE(cb.empty());
    EXPECT_EQ(fs::path(ca[0]).filename(), fs::path(cb[0]).filename());
    EXPECT_TRUE(slurp(ca[0]) == slurp(cb[0])) << mode << ": final checkpoints differ";
    const std::string replay_a = fs::path(ca[0]).replace_extension(".replay"),
                      replay_b = fs::path(cb[0]).replace_extension(".replay");
    ASSERT_TRUE(fs::exists(replay_a) && fs::exists(replay_b)) << "the default keeps the replay beside the checkpoint";
    EXPECT_TRUE(slurp(replay_a) == slurp(replay_b)) << mode << ": final replays differ";
    // Three evaluations (0, 1000, 2000 env steps) and one at the end (3000).
    std::stringstream ev(slurp(a + "/eval.csv"));
    std::string line;
    int rows = 0;
    while (std::getline(ev, line)) ++rows;
    EXPECT_EQ(rows, 1 + 4) << mode;
  }
}

// The files a run leaves: checkpoint_keep checkpoints and one replay file, the newest checkpoint's.
std::vector<std::string> files_ending(const std::string& dir, const std::string& ext) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ext) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

TEST(Train, OnlyTheNewestCheckpointKeepsAReplayFile) {
  const std::string d = fresh("train_replay_files");
  ASSERT_EQ(run("--mode state --run-dir " + d + kTiny + " --set num_env_steps=3000 --set checkpoint_every=50 --quiet")
                .status,
            0);
  const auto ckpts = files_ending(d, ".rcac"), replays = files_ending(d, ".replay");
  ASSERT_EQ(ckpts.size(), 2u) << "checkpoint_keep: 2";
  ASSERT_EQ(replays.size(), 1u);
  EXPECT_EQ(fs::path(replays[0]).stem(), fs::path(ckpts.back()).stem()) << "the replay is the newest checkpoint's";
}

// Where the replay is truly gone (its file removed, or a run with checkpoint_replay: false), the resume says so
// and refills with the current policy before updating again; the run goes on.
TEST(Train, AResumeWithoutItsReplaySaysSoAndRefills) {
  const std::string d = fresh("train_replay_lost");
  ASSERT_EQ(run("--mode state --run-dir " + d + kTiny + " --set num_env_steps=1000 --quiet").status, 0);
  for (const auto& f : files_ending(d, ".replay")) fs::remove(d + "/" + f);
  const Result r = run("--resume " + d + " --set num_env_steps=2000 --quiet");
  EXPECT_EQ(r.status, 0) << r.out;
  const std::string log = slurp(d + "/train.log");
  EXPECT_NE(log.find("no replay contents were saved"), std::string::npos) << log;
  EXPECT_NE(log.find("refills with the current policy"), std::string::npos) << log;
}

// The env steps column of a CSV file (its first), row by row.
std::vector<int64_t> first_column(const std::string& path) {
  std::stringstream in(slurp(path));
  std::string line;
  std::vector<int64_t> v;
  std::getline(in, line);  // header
  while (std::getline(in, line)) v.push_back(std::stoll(line.substr(0, line.find(','))));
  return v;
}

// A run whose length is not a multiple of eval_every still ends with an evaluation (and a diagnostics row) at its
// end; resuming the finished run adds none twice; a longer resume goes on on the grid and ends at its own end.
TEST(Train, EveryRunEndsWithAnEvaluationAtItsEnd) {
  const std::string d = fresh("train_final_eval");
  const std::string grid = " --set eval_every=2000 --set eval_episodes=1";
  ASSERT_EQ(run("--mode sac_ae --run-dir " + d + kTiny + grid + " --set num_env_steps=3000 --quiet").status, 0);
  EXPECT_EQ(first_column(d + "/eval.csv"), (std::vector<int64_t>{0, 2000, 3000}));
  EXPECT_EQ(first_column(d + "/diagnostics.csv"), (std::vector<int64_t>{0, 2000, 3000}));
  const Result again = run("--resume " + d + " --quiet");
  EXPECT_EQ(again.status, 0) << again.out;
  EXPECT_EQ(first_column(d + "/eval.csv"), (std::vector<int64_t>{0, 2000, 3000}));
  const Result longer = run("--resume " + d + " --set num_env_steps=5000 --quiet");
  EXPECT_EQ(longer.status, 0) << longer.out;
  EXPECT_EQ(first_column(d + "/eval.csv"), (std::vector<int64_t>{0, 2000, 3000, 4000, 5000}));
  EXPECT_EQ(first_column(d + "/diagnostics.csv"), (std::vector<int64_t>{0, 2000, 3000, 4000, 5000}));
}

TEST(Train, ResumeRefusesAConfigThatChangesTheRun) {
  const std::string d = fresh("train_conflict");
  ASSERT_EQ(run("--mode state --run-dir " + d + kTiny + " --set num_env_steps=1000 --quiet").status, 0);
  const Result r = run("--resume " + d + " --set critic_lr=0.01");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("critic_lr"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("cannot resume"), std::string::npos) << r.out;
}

// A run made before a config key existed (its config.yaml and its checkpoint's config lack the key) resumes with
// the key's default.
TEST(Train, ARunOlderThanAConfigKeyStillResumes) {
  const std::string d = fresh("train_oldkeys");
  ASSERT_EQ(run("--mode state --run-dir " + d + kTiny + " --set num_env_steps=1000 --quiet").status, 0);
  auto drop_key = [](const std::string& text) {
    std::stringstream in(text), out;
    std::string line;
    while (std::getline(in, line))
      if (line.rfind("replay_checksums:", 0) != 0) out << line << "\n";
    return out.str();
  };
  {
    const std::string cfg = slurp(d + "/config.yaml");
    ASSERT_NE(cfg.find("replay_checksums:"), std::string::npos);
    std::ofstream(d + "/config.yaml", std::ios::trunc) << drop_key(cfg);
  }
  for (const auto& p : learner::list_checkpoints(d)) {
    learner::Blobs b = learner::read_checkpoint(p);
    b["config"] = drop_key(b["config"]);
    const int64_t update = std::stoll(fs::path(p).stem().string().substr(5));
    learner::write_checkpoint(d, update, b, 10);
  }
  const Result r = run("--resume " + d + " --set num_env_steps=1500 --quiet");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_NE(slurp(d + "/config.yaml").find("replay_checksums: false"), std::string::npos) << "the default filled in";
}

TEST(Train, CorruptCheckpointIsRefusedWithAClearMessage) {
  const std::string d = fresh("train_corrupt");
  ASSERT_EQ(run("--mode state --run-dir " + d + kTiny + " --set num_env_steps=1000 --quiet").status, 0);
  const auto all = learner::list_checkpoints(d);
  ASSERT_FALSE(all.empty());
  for (const auto& p : all) fs::resize_file(p, fs::file_size(p) - 1);
  const Result r = run("--resume " + d + " --set num_env_steps=2000");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.out.find("truncated"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("no intact checkpoint"), std::string::npos) << r.out;
}

// A bad flag or value: CLI11's message and the documented status 2 (not CLI11's own 105–114); --help is 0.
TEST(Train, BadFlagsAndValuesExitWithStatus2) {
  const std::string d = fresh("train_badflags");
  for (const std::string args : {"--seed -3", "--sede 3", "--threads 2", "--mode state --seed 99999999999"}) {
    const Result r = run("--run-dir " + d + " " + args);
    EXPECT_EQ(r.status, 2) << args << ": " << r.out;
    EXPECT_FALSE(r.out.empty()) << args << ": no message";
  }
  EXPECT_FALSE(fs::exists(d));
  EXPECT_EQ(run("--help").status, 0);
}

TEST(Train, ExistingRunDirectoryIsNotOverwritten) {
  const std::string d = fresh("train_exists");
  ASSERT_EQ(run("--mode state --run-dir " + d + kTiny + " --set num_env_steps=1000 --quiet").status, 0);
  const Result r = run("--mode state --run-dir " + d + kTiny);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("--resume"), std::string::npos) << r.out;
}

// Starts rcac-train in the background with `args`; out_fd (≥ 0) becomes its stdout and stderr.
pid_t start_run(const std::string& args, int out_fd = -1) {
  const pid_t pid = fork();
  if (pid == 0) {
    setenv("OMP_NUM_THREADS", "1", 1);
    if (out_fd >= 0) dup2(out_fd, 1), dup2(out_fd, 2);
    std::vector<std::string> parts;
    std::stringstream ss(args);
    std::string w;
    while (ss >> w) parts.push_back(w);
    std::vector<char*> argv{const_cast<char*>(RCAC_TRAIN_BIN)};
    for (auto& p : parts) argv.push_back(p.data());
    argv.push_back(nullptr);
    execv(RCAC_TRAIN_BIN, argv.data());
    _exit(127);
  }
  return pid;
}

// A long tiny rcac run.
pid_t start_long_run(const std::string& dir, bool quiet, int out_fd = -1) {
  return start_run("--mode rcac --run-dir " + dir + kTiny + " --set num_env_steps=100000" + (quiet ? " --quiet" : ""),
                   out_fd);
}

// The number of train.csv rows (updates logged) so far.
int train_rows(const std::string& dir) {
  std::stringstream in(slurp(dir + "/train.csv"));
  std::string line;
  int n = -1;
  while (std::getline(in, line)) ++n;
  return std::max(n, 0);
}

bool has_segment(const std::string& prefix) {
  for (const auto& e : fs::directory_iterator("/dev/shm"))
    if (e.path().string().rfind(prefix, 0) == 0) return true;
  return false;
}

// Waits for pid's exit and checks the clean stop: exit 0, a stop checkpoint, no segment left, and a resumable run.
void expect_clean_stop(pid_t pid, const std::string& dir) {
  const std::string shm = "/dev/shm/rcac.train-" + std::to_string(pid) + "-";
  int st = 0;
  waitpid(pid, &st, 0);
  ASSERT_TRUE(WIFEXITED(st)) << "killed by signal " << (WIFSIGNALED(st) ? WTERMSIG(st) : 0);
  EXPECT_EQ(WEXITSTATUS(st), 0);
  const std::string log = slurp(dir + "/train.log");
  EXPECT_NE(log.find("checkpoint (stop)"), std::string::npos) << log;
  EXPECT_FALSE(has_segment(shm)) << "segment left behind: " << shm;
  const Result r = run("--resume " + dir + " --set num_env_steps=1000 --quiet");
  EXPECT_EQ(r.status, 0) << r.out;
}

// One process per run folder: while a run trains, a second rcac-train on its folder — a resume (a local sweep
// beside a Slurm task) or a fresh start — is refused with exit 2 naming the holder's pid and host, writes nothing
// into the folder's logs, and the first run goes on to a clean stop.
TEST(Train, ASecondProcessOnARunningFolderIsRefusedNamingTheHolder) {
  const std::string d = fresh("train_locked");
  const pid_t pid = start_long_run(d, true);
  ASSERT_TRUE(testing::wait_until([&] { return fs::exists(d + "/train.csv") && train_rows(d) >= 1; }, 120 * testing::kSlow));
  const std::string log_before = slurp(d + "/train.log");
  char host[256] = {};
  gethostname(host, sizeof host - 1);
  for (const std::string& args : {"--resume " + d + " --quiet", "--mode rcac --run-dir " + d + kTiny}) {
    const Result r = run(args);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.out;
    EXPECT_NE(r.out.find("in use by pid " + std::to_string(pid) + " on host " + host + " (rcac-train"),
              std::string::npos) << r.out;
  }
  EXPECT_EQ(slurp(d + "/train.log").substr(0, log_before.size()), log_before);
  EXPECT_EQ(slurp(d + "/train.log").find("resumed from"), std::string::npos);
  kill(pid, SIGINT);
  expect_clean_stop(pid, d);  // resumes it afterwards: the lock went with the process
}

// Whether process `pid` catches signal `sig` (its handler installed: /proc's SigCgt mask). A signal sent before
// that would meet the default action in the dynamic loader, before main, which no program can help.
bool catches(pid_t pid, int sig) {
  const std::string st = slurp("/proc/" + std::to_string(pid) + "/status");
  const size_t at = st.find("SigCgt:");
  if (at == std::string::npos) return false;
  return (std::stoull(st.substr(at + 7, st.find('\n', at) - at - 7), nullptr, 16) >> (sig - 1)) & 1;
}

// A stop (mpirun forwards SIGUSR1; Slurm sends SIGTERM) that comes while rcac-train starts — MPI, the config, the run
// folder's lock — is a stop, not the default action's death: the handlers come first. Held here inside the lock's
// 2-s wait (the test holds the folder), where the handlers used to be missing: killed by the signal before, the
// folder's refusal (exit 2) now.
TEST(Train, AStopDuringStartUpIsAStopNotADeath) {
  for (const int sig : {SIGUSR1, SIGTERM}) {
    SCOPED_TRACE(sig);
    const std::string d = fresh("train_early_stop");
    fs::create_directories(d);
    RunFolderLock held(d, "the test");
    const pid_t pid = start_run("--mode rcac --run-dir " + d + kTiny + " --quiet");
    ASSERT_TRUE(testing::wait_until([&] { return catches(pid, sig); }, 20 * testing::kSlow));  // main has begun
    kill(pid, sig);  // in start-up: the lock's 2-s wait for the holder, or just before it
    int st = 0;
    waitpid(pid, &st, 0);
    EXPECT_FALSE(WIFSIGNALED(st)) << "killed by signal " << WTERMSIG(st);
    ASSERT_TRUE(WIFEXITED(st));
    EXPECT_EQ(WEXITSTATUS(st), 2);
  }
}

// A stop that came during start-up ends the run before its first evaluation (ten pixel episodes at full size could
// outlast a scheduler's grace time): the holder lets go of the folder inside the 2-s wait, rcac-train goes on with
// the stop already asked and writes its stop checkpoint at once, exit 0, no "eval at". Before, it evaluated at 0
// first.
TEST(Train, AStopAskedDuringStartUpEndsTheRunBeforeItsFirstEvaluation) {
  const std::string d = fresh("train_early_stop_released");
  fs::create_directories(d);
  auto held = std::make_unique<RunFolderLock>(d, "the test");
  const pid_t pid = start_run("--mode rcac --run-dir " + d + kTiny + " --set num_env_steps=100000 --quiet");
  ASSERT_TRUE(testing::wait_until([&] { return catches(pid, SIGUSR1); }, 20 * testing::kSlow));  // main has begun
  kill(pid, SIGUSR1);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  held.reset();  // inside the 2-s wait (or before it): the run takes the folder and goes on
  int st = 0;
  waitpid(pid, &st, 0);
  ASSERT_TRUE(WIFEXITED(st)) << "killed by signal " << WTERMSIG(st);
  EXPECT_EQ(WEXITSTATUS(st), 0) << slurp(d + "/train.log");
  const std::string log = slurp(d + "/train.log");
  EXPECT_EQ(log.find("eval at"), std::string::npos) << log;
  EXPECT_NE(log.find("checkpoint (stop)"), std::string::npos) << log;
}

// SIGINT (Ctrl-C), SIGTERM and SIGHUP (a closed terminal, a dropped ssh connection) all stop the run cleanly.
class TrainStopSignal : public ::testing::TestWithParam<int> {};

TEST_P(TrainStopSignal, StopsWithACheckpointAndLeavesNoSegment) {
  const int sig = GetParam();
  const std::string d = fresh("train_stop_" + std::to_string(sig));
  const pid_t pid = start_long_run(d, true);
  ASSERT_TRUE(testing::wait_until([&] { return fs::exists(d + "/train.csv") && train_rows(d) >= 1; }, 120 * testing::kSlow));
  EXPECT_TRUE(has_segment("/dev/shm/rcac.train-" + std::to_string(pid) + "-"));
  kill(pid, sig);
  expect_clean_stop(pid, d);
}

INSTANTIATE_TEST_SUITE_P(Signals, TrainStopSignal, ::testing::Values(SIGINT, SIGTERM, SIGHUP),
                         [](const auto& info) { return std::string(sigabbrev_np(info.param)); });

// A stop checkpoints wherever the signal finds the loop: mid-episode (the simulation, the frame stack and the
// episode's place in the replay go with it) or inside the init burst (the action chosen before the burst too).
// Either way the resumed run's files equal those of a run never stopped. Where the signal lands is up to timing,
// so a case whose stop fell on an episode boundary (one agent step in 125) is tried again. State mode has no frame
// stack to keep, only the simulation.
TEST(Train, AStopMidEpisodeOrInsideTheInitBurstResumesBitIdentically) {
  struct Case {
    std::string name, mode, args;
    int stop_at_rows;  // SIGINT once train.csv has this many rows (train_log_every 10: updates / 10)
    bool in_burst;
  };
  const std::vector<Case> cases = {
      {"episode", "rcac", kTiny + " --set num_env_steps=2000", 10, false},  // after the 40-update burst, mid-episode
      {"burst", "rcac", kTiny + " --set init_steps=200 --set num_env_steps=2000", 5, true},  // 50 updates into 200
      // State mode with kTiny's networks runs ≈ 2 000 agent steps/s, so a stop aimed anywhere lands on the next
      // boundary's evaluation as often as not: wider networks (≈ 400 steps/s here) and a stop at update 170,
      // 45 agent steps into the second episode and 80 before its end.
      {"state_episode", "state",
       kTiny + " --set num_env_steps=3000 --set threads=1 --set hidden_dim=256 --set batch_size=128", 17, false},
  };
  for (const Case& k : cases) {
    const std::string a = fresh("train_mid_a_" + k.name);
    const Result ra = run("--mode " + k.mode + " --run-dir " + a + k.args + " --quiet");
    ASSERT_EQ(ra.status, 0) << ra.out;
    bool mid_episode = false;
    for (int attempt = 0; attempt < 5 && !mid_episode; ++attempt) {
      const std::string b = fresh("train_mid_b_" + k.name);
      const pid_t pid = start_run("--mode " + k.mode + " --run-dir " + b + k.args + " --quiet");
      ASSERT_TRUE(testing::wait_until([&] { return fs::exists(b + "/train.csv") && train_rows(b) >= k.stop_at_rows; },
                                      120 * testing::kSlow));
      kill(pid, SIGINT);
      int st = 0;
      waitpid(pid, &st, 0);
      ASSERT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0) << k.name;
      const auto stops = learner::list_checkpoints(b);
      ASSERT_FALSE(stops.empty());
      const int64_t stop_update = std::stoll(fs::path(stops[0]).stem().string().substr(5));
      if (k.in_burst) {
        ASSERT_LT(stop_update, 200) << "the stop came after the burst: a slower poll than expected";
      }
      // Cartpole's episodes are 1 000 env steps: a stop at any other multiple of 8 (the action repeat) is inside one.
      const std::string stop_log = slurp(b + "/train.log");
      const size_t at = stop_log.rfind("stopped after ");
      ASSERT_NE(at, std::string::npos) << stop_log;
      EXPECT_NE(stop_log.find("continue it: rcac-train --resume " + fs::absolute(b).lexically_normal().string()),
                std::string::npos) << stop_log;
      mid_episode = std::stoll(stop_log.substr(at + 14)) % 1000 != 0;
      if (!mid_episode) continue;  // the stop fell on a boundary: that case is the test above's
      const Result rb = run("--resume " + b + " --quiet");
      ASSERT_EQ(rb.status, 0) << rb.out;
      const std::string log = slurp(b + "/train.log");
      EXPECT_NE(log.find("continuing episode"), std::string::npos) << log;
      EXPECT_EQ(slurp(a + "/eval.csv"), slurp(b + "/eval.csv")) << k.name;
      EXPECT_EQ(without_timing(slurp(a + "/train.csv")), without_timing(slurp(b + "/train.csv"))) << k.name;
      EXPECT_EQ(slurp(a + "/diagnostics.csv"), slurp(b + "/diagnostics.csv")) << k.name;
      const auto ca = learner::list_checkpoints(a), cb = learner::list_checkpoints(b);
      ASSERT_FALSE(ca.empty() || cb.empty());
      EXPECT_EQ(fs::path(ca[0]).filename(), fs::path(cb[0]).filename()) << k.name;
      EXPECT_TRUE(slurp(ca[0]) == slurp(cb[0])) << k.name << ": final checkpoints differ";
      EXPECT_TRUE(slurp(fs::path(ca[0]).replace_extension(".replay")) ==
                  slurp(fs::path(cb[0]).replace_extension(".replay")))
          << k.name << ": final replays differ";
    }
    EXPECT_TRUE(mid_episode) << k.name << ": five stops in a row fell on an episode boundary";
  }
}

// `rcac-train … | tee log` with tee gone: the console pipe closes mid-run. The run goes on (the log file keeps
// everything), and still stops cleanly.
TEST(Train, AClosedConsolePipeDoesNotStopTheRun) {
  const std::string d = fresh("train_closed_pipe");
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  const pid_t pid = start_long_run(d, false, fds[1]);
  close(fds[1]);
  char buf[256];
  ASSERT_GT(read(fds[0], buf, sizeof buf), 0) << "rcac-train prints to its console";
  ASSERT_TRUE(testing::wait_until([&] { return fs::exists(d + "/train.csv") && train_rows(d) >= 1; }, 120 * testing::kSlow));
  close(fds[0]);  // the reader is gone: every console write from now on meets EPIPE
  const int rows = train_rows(d);
  EXPECT_TRUE(testing::wait_until([&] { return train_rows(d) >= rows + 2; }, 120 * testing::kSlow)) << "training went on";
  int st = 0;
  ASSERT_EQ(waitpid(pid, &st, WNOHANG), 0) << "rcac-train ended after its console pipe closed";
  kill(pid, SIGTERM);
  expect_clean_stop(pid, d);
}

TEST(Train, CsvFilesHaveTheDocumentedColumns) {
  const std::string d = fresh("train_columns");
  ASSERT_EQ(run("--mode rcac --run-dir " + d + kTiny + " --set num_env_steps=1000 --quiet").status, 0);
  const std::string train = slurp(d + "/train.csv");
  EXPECT_EQ(train.substr(0, train.find('\n')),
            "update,env_steps,agent_steps,critic_loss,actor_loss,alpha_loss,alpha,neg_log_pi,rae_loss,cure_critic_loss,"
            "cure_actor_loss,cure_alpha_loss,alpha_cure,rcure_mean,rcure_max,q_mean,update_ms");
  const std::string eval = slurp(d + "/eval.csv");
  EXPECT_EQ(eval.substr(0, eval.find('\n')), "env_steps,agent_steps,updates,mean,std,min,max,return_0,return_1");
  EXPECT_TRUE(fs::exists(d + "/config.yaml"));
  EXPECT_NE(slurp(d + "/config.yaml").find("mode: rcac"), std::string::npos);
  // diagnostics.csv: the matched exclusive shares with their permutation test, and r_cure's distinct states and
  // standard errors, in the row at the run's end (π_cure acted: p_curious 0.2 over ~500 agent steps).
  std::stringstream diag(slurp(d + "/diagnostics.csv"));
  std::string head, line, last;
  std::getline(diag, head);
  while (std::getline(diag, line)) last = line;
  auto split = [](const std::string& l) {
    std::vector<std::string> out;
    std::stringstream in(l);
    for (std::string cell; std::getline(in, cell, ',');) out.push_back(cell);
    return out;
  };
  const auto names = split(head), cells = split(last);
  ASSERT_EQ(names.size(), cells.size()) << last;
  auto col = [&](const std::string& name) {
    const auto it = std::find(names.begin(), names.end(), name);
    EXPECT_NE(it, names.end()) << name << " in " << head;
    return it == names.end() ? std::nan("") : std::stod(cells[static_cast<size_t>(it - names.begin())]);
  };
  EXPECT_GT(col("states_cure"), 0);
  EXPECT_EQ(col("states_matched"), std::min(col("states_task"), col("states_cure")));
  EXPECT_GE(col("excl_cure_p"), 1.0 / 21);
  EXPECT_LE(col("excl_cure_p"), 1.0);
  EXPECT_GE(col("excl_cure_matched_sd"), 0);
  EXPECT_LE(col("excl_cure_matched") + col("excl_task_matched"), 1);
  EXPECT_GT(col("excl_cure_null"), 0);
  for (const char* s : {"task", "cure"}) {
    const double distinct = col(std::string("distinct_") + s), samples = col(std::string("n_") + s);
    EXPECT_GT(distinct, 1) << s;
    EXPECT_LE(distinct, samples) << s;  // resampled transitions: never more states than samples
    EXPECT_GT(col(std::string("rcure_se_") + s), 0) << s;
    EXPECT_GT(col(std::string("rcure_new_se_") + s), 0) << s;
  }
}

}  // namespace
}  // namespace rcac

namespace rcac {
namespace {

using testing::kSlow;  // the hang bounds scale with AddressSanitizer's slowdown

// rcac-train over 2 MPI ranks on loopback. OpenMPI refuses root unless these are set: set for these commands only.
// A command that hangs is killed after 120 s (360 s under ASan; a test of a hang must end). env: more variables.
Result run_ranks(int n, const std::string& args, const std::string& env = "") {
  // ASan: OpenMPI keeps allocations past MPI_Finalize, which the leak check would count against rcac.
  return testing::run_command("OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_NUM_THREADS=1 "
                              "ASAN_OPTIONS=detect_leaks=0 " + env + " timeout -k 10 " + std::to_string(120 * kSlow) + " " +
                              std::string(RCAC_MPIEXEC) + " --oversubscribe -np " + std::to_string(n) + " " +
                              std::string(RCAC_TRAIN_BIN) + " " + args + " 2>&1");
}

TEST(TrainRanks, TwoRanksRunOneRunAndResumeItBitIdentically) {
  const std::string a = fresh("train_ranks_a"), b = fresh("train_ranks_b");
  const Result ra = run_ranks(2, "--mode rcac --run-dir " + a + kTiny + " --set num_env_steps=4000 --quiet");
  ASSERT_EQ(ra.status, 0) << ra.out;
  // Rank 0 writes the run; rank 1 its own checkpoints (with its replay shard) and log, and is not a run itself.
  EXPECT_TRUE(fs::exists(a + "/config.yaml") && fs::exists(a + "/diagnostics.csv"));
  EXPECT_FALSE(fs::exists(a + "/rank-1/config.yaml") || fs::exists(a + "/rank-1/eval.csv"));
  EXPECT_FALSE(learner::list_checkpoints(a + "/rank-1").empty());
  // The run's env steps count both ranks, whose episodes end together: 2 × 1 000 env steps between boundaries, so
  // the evaluations (eval_every 1 000) fall at 0, 2 000, 4 000.
  std::stringstream ev(slurp(a + "/eval.csv"));
  std::string line;
  std::vector<std::string> steps;
  std::getline(ev, line);
  while (std::getline(ev, line)) steps.push_back(line.substr(0, line.find(',')));
  EXPECT_EQ(steps, (std::vector<std::string>{"0", "2000", "4000"})) << slurp(a + "/eval.csv");

  const Result rb1 = run_ranks(2, "--mode rcac --run-dir " + b + kTiny + " --set num_env_steps=2000 --quiet");
  ASSERT_EQ(rb1.status, 0) << rb1.out;
  const Result rb2 = run_ranks(2, "--resume " + b + " --set num_env_steps=4000 --quiet");
  ASSERT_EQ(rb2.status, 0) << rb2.out;
  EXPECT_EQ(slurp(a + "/eval.csv"), slurp(b + "/eval.csv"));
  EXPECT_EQ(without_timing(slurp(a + "/train.csv")), without_timing(slurp(b + "/train.csv")));
  EXPECT_EQ(slurp(a + "/diagnostics.csv"), slurp(b + "/diagnostics.csv"));

  // Another number of ranks is refused, naming it.
  const Result one = run("--resume " + b + " --set num_env_steps=4000 --quiet");
  EXPECT_EQ(one.status, 2) << one.out;
  EXPECT_NE(slurp(b + "/train.log").find("made by 2 ranks"), std::string::npos) << slurp(b + "/train.log");
  // A batch that does not split over the ranks is refused before anything runs.
  const std::string o = fresh("train_ranks_odd");
  const Result odd = run_ranks(2, "--mode rcac --run-dir " + o + kTiny + " --set batch_size=9 --set num_env_steps=1000 --quiet");
  EXPECT_NE(odd.status, 0);
  EXPECT_NE(slurp(o + "/train.log").find("does not split over 2 ranks"), std::string::npos) << odd.out;
  EXPECT_TRUE(learner::list_checkpoints(o).empty());
}

// Under a plain `srun -n 2` (no --mpi=pmix) rcac-train refuses with exit 2, naming the flag, before it touches a
// folder (rcac-launch: Launch.BadInputIsRefusedWithAClearMessage).
TEST(TrainRanks, SrunTasksWithoutAnMpiRankAreRefusedNamingMpiPmix) {
  const std::string d = fresh("train_srun_no_pmix");
  const Result r = testing::run_command("env -u PMIX_RANK -u PMI_RANK SLURM_STEP_NUM_TASKS=2 SLURM_PROCID=1 " +
                                        std::string(RCAC_TRAIN_BIN) + " --mode rcac --run-dir " + d + kTiny +
                                        " --quiet 2>&1");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("srun --mpi=pmix"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("RCAC_SRUN_INDEPENDENT_RUNS=1"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(d));
}

// Ranks that would run different things are refused before anything runs, naming the key: mpirun's two app
// contexts with other num_env_steps hung before (rank 0 finished and waited in MPI_Finalize, rank 1 in its stop
// agreement) until killed.
TEST(TrainRanks, RanksWithAnotherConfigurationAreRefusedNamingTheKey) {
  const std::string d = fresh("train_ranks_mismatch");
  const std::string common = " --mode rcac --run-dir " + d + kTiny + " --quiet";
  const auto t0 = std::chrono::steady_clock::now();
  const Result r = testing::run_command(
      "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_NUM_THREADS=1 ASAN_OPTIONS=detect_leaks=0 "
      "timeout -k 10 " + std::to_string(120 * kSlow) + " " + std::string(RCAC_MPIEXEC) + " --oversubscribe -np 1 " +
      RCAC_TRAIN_BIN + common + " --set num_env_steps=2000 : -np 1 " + RCAC_TRAIN_BIN + common +
      " --set num_env_steps=4000 2>&1");
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_LT(took, 60.0 * kSlow) << r.out;
  EXPECT_NE(r.out.find("'num_env_steps' is 4000 on rank 1, 2000 on rank 0"), std::string::npos) << r.out;
  EXPECT_TRUE(learner::list_checkpoints(d).empty());
}

// After a resume the ranks compare the learner's state hash, not only the update: rank 1's checkpoint of the common
// update holding another state of the learner's noise generator (one bit of it, the file rewritten whole and intact)
// is refused on every rank before any update. Before, the ranks went on from two states without a word.
TEST(TrainRanks, AResumeWhoseRanksHoldAnotherStateIsRefused) {
  const std::string d = fresh("train_ranks_other_state");
  const Result r1 = run_ranks(2, "--mode rcac --run-dir " + d + kTiny + " --set num_env_steps=1000 --quiet");
  ASSERT_EQ(r1.status, 0) << r1.out;
  const auto ck = learner::list_checkpoints(d + "/rank-1");
  ASSERT_FALSE(ck.empty());
  learner::Blobs b = learner::read_checkpoint(ck[0]);
  ASSERT_TRUE(b.count("learner.noise_rng"));
  b["learner.noise_rng"][0] ^= 1;  // a bit of the generator's key: a valid state, another one
  const int64_t update = learner::checkpoint_update(ck[0]);
  learner::write_checkpoint(d + "/rank-1", update, b, 2);
  const Result r2 = run_ranks(2, "--resume " + d + " --set num_env_steps=4000 --quiet");
  EXPECT_EQ(r2.status, 2) << r2.out;  // agreed by every rank: the refusal's status
  EXPECT_NE(slurp(d + "/train.log").find("the learner's state hash after the resume differs from rank 0's on rank(s) 1"),
            std::string::npos) << slurp(d + "/train.log") << r2.out;
  EXPECT_EQ(learner::list_checkpoints(d).front(), ck[0].substr(0, ck[0].find("/rank-1")) + ck[0].substr(ck[0].find("/rank-1") + 7))
      << "rank 0 wrote a checkpoint after the refusal";
}

// One rank's failure ends the job, never a hang: a NaN reward on rank 1 alone (a test's fault switch) is seen by
// both ranks at the same update (the mean of the next collective), both stop with status 3; a checkpoint that cannot
// be written on rank 1 alone ends every rank through MPI_Abort. Each within 60 s (the command is killed at 120 s).
TEST(TrainRanks, OneRanksFailureEndsTheWholeJob) {
  struct Case {
    const char* name;
    std::string fault;
    bool agreed;
  };
  for (const Case& k : {Case{"nan", "RCAC_TEST_FAULT_NAN_REWARD=1@60", true},
                        Case{"ckpt", "RCAC_TEST_FAULT_CHECKPOINT=rank-1@100", false}}) {
    SCOPED_TRACE(k.name);
    const std::string d = fresh(std::string("train_ranks_fault_") + k.name);
    const auto t0 = std::chrono::steady_clock::now();
    const Result r = run_ranks(2, "--mode rcac --run-dir " + d + kTiny +
                                      " --set num_env_steps=100000 --set checkpoint_every=50 --quiet",
                               k.fault);
    const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_NE(r.status, 0) << r.out;
    EXPECT_LT(took, 60.0 * kSlow) << r.out;
    const std::string log0 = slurp(d + "/train.log"), log1 = slurp(d + "/rank-1/train.log");
    if (k.agreed) {
      for (const std::string* log : {&log0, &log1})
        EXPECT_NE(log->find("(the ranks' mean) is not finite"), std::string::npos) << *log;
      EXPECT_NE(log1.find("this rank's reward"), std::string::npos) << log1;
      EXPECT_EQ(r.out.find("MPI_Abort"), std::string::npos) << r.out;
    } else {
      EXPECT_NE(log1.find("RCAC_TEST_FAULT_CHECKPOINT"), std::string::npos) << log1;
      EXPECT_NE(r.out.find("ending every rank of the job (MPI_Abort)"), std::string::npos) << r.out;
    }
  }
}

// A rank killed between the ranks' checkpoints leaves them one apart: rank 1's newest removed, the resume goes on
// from the newest update both hold (two are kept over several ranks), says so, and ends as the run should.
TEST(TrainRanks, AResumeContinuesFromTheCheckpointEveryRankHolds) {
  const std::string d = fresh("train_ranks_common");
  ASSERT_EQ(run_ranks(2, "--mode rcac --run-dir " + d + kTiny + " --set num_env_steps=4000 --set checkpoint_every=60 "
                         "--quiet").status, 0);
  const auto ck1 = learner::list_checkpoints(d + "/rank-1");
  ASSERT_GE(ck1.size(), 2u) << "over several ranks two checkpoints are kept";
  const int64_t newest = learner::checkpoint_update(ck1[0]), older = learner::checkpoint_update(ck1[1]);
  fs::remove(ck1[0]);
  const Result r = run_ranks(2, "--resume " + d + " --set num_env_steps=6000 --quiet");
  EXPECT_EQ(r.status, 0) << r.out << slurp(d + "/train.log");
  const std::string log0 = slurp(d + "/train.log");
  EXPECT_NE(log0.find("resuming from update " + std::to_string(older) + ", the newest checkpoint every rank holds"),
            std::string::npos) << log0;
  EXPECT_GT(learner::checkpoint_update(learner::list_checkpoints(d)[0]), newest);
  std::stringstream ev(slurp(d + "/eval.csv"));
  std::string line, last;
  while (std::getline(ev, line)) last = line;
  EXPECT_EQ(last.substr(0, last.find(',')), "6000") << slurp(d + "/eval.csv");
}

}  // namespace
}  // namespace rcac
