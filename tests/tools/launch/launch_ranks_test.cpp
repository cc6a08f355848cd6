// launch_ranks_test.cpp — `mpirun -np 2 rcac-launch` on loopback, as real processes on real segments, with the tiny
// pixel configuration: a run over two ranks that acts, learns, evaluates on rank 0, fills the ranks table (equal
// state hashes), and stops cleanly with exit 0 on SIGUSR1 to mpirun; a SIGKILLed learner of rank 1 that stops the
// whole run within 60 s with exit ≠ 0, a message naming rank 1 and no segment left, then a --resume that continues;
// ranks in node-local folders that resume from the update they agree on; the refusals (a batch that does not
// split, a rank with another config, a resume with another rank count).
// OpenMPI refuses root unless its allow-run-as-root variables are set: this test sets them for its own children.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sched.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "ipc/control.h"
#include "ipc/replay.h"
#include "learner/checkpoint.h"
#include "tests/tools/launch/live_run.h"
#include "tests/tools/run_command.h"

namespace rcac {
namespace {

namespace fs = std::filesystem;
using testing::kSlow;  // the hang bounds scale with AddressSanitizer's slowdown
using testing::kTiny;
using testing::slurp;
using testing::wait_exit;
using testing::wait_until;

class LaunchRanks : public ::testing::Test {
 protected:
  void SetUp() override {
    setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
    setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
    setenv("ASAN_OPTIONS", "detect_leaks=0", 1);  // OpenMPI keeps allocations past MPI_Finalize
  }
  static std::string fresh(const std::string& name) {
    const std::string d = ::testing::TempDir() + "/ranks_" + name + "_" + std::to_string(::getpid());
    fs::remove_all(d);
    return d;
  }
  // mpirun -np 2 rcac-launch --actors 1 --run-dir dir <tiny> <extra>, in the background.
  static pid_t start(const std::string& dir, std::vector<std::string> extra, const std::string& out) {
    std::vector<std::string> argv = {RCAC_MPIEXEC, "--oversubscribe", "-np", "2", RCAC_LAUNCH_BIN, "--actors", "1",
                                     "--run-dir", dir};
    argv.insert(argv.end(), kTiny.begin(), kTiny.end());
    argv.insert(argv.end(), extra.begin(), extra.end());
    return testing::spawn_process(argv, out);
  }
  // Rank 0's live control block (its run directory is the run's).
  static std::unique_ptr<ipc::Control> attach_rank0(const std::string& dir) {
    std::optional<std::string> id;
    EXPECT_TRUE(wait_until([&] { return (id = testing::find_run(dir)).has_value(); }, 90 * kSlow)) << "rank 0 never appeared";
    if (!id) return nullptr;
    EXPECT_EQ(id->substr(id->size() - 3), "-r0");
    return std::make_unique<ipc::Control>(ipc::Control::attach_any(*id, ipc::Access::kReadOnly));
  }
  // No segment of this run (any rank) is left in /dev/shm.
  static bool no_segments(const std::string& dir) {
    const std::string base = fs::path(dir).filename().string().substr(0, 24);
    for (const auto& r : ipc::list_runs())
      if (r.rfind(base, 0) == 0) return false;
    return true;
  }
  // The update of a directory's newest checkpoint (ckpt-<update>.rcac), -1 if none.
  static int64_t newest_update(const std::string& dir) {
    const auto c = learner::list_checkpoints(dir);
    return c.empty() ? -1 : std::stoll(fs::path(c.front()).stem().string().substr(5));
  }
  // A rank that stopped before writing its last checkpoint: the folder's newest (and its replay) removed; the
  // update of the newest left.
  static int64_t drop_newest(const std::string& dir) {
    const auto ck = learner::list_checkpoints(dir);
    fs::remove(ck.at(0));
    fs::remove(fs::path(ck.at(0)).replace_extension(".replay"));
    return newest_update(dir);
  }
  // A process's Cpus_allowed_list, and the node's cpuset as this test's own cgroup gives it.
  static std::string cpus_of(uint64_t pid) {
    const std::string st = slurp("/proc/" + std::to_string(pid) + "/status");
    const size_t at = st.find("Cpus_allowed_list:");
    if (at == std::string::npos) return "?";
    std::string mine = st.substr(at + 18, st.find('\n', at) - at - 18);
    mine.erase(0, mine.find_first_not_of(" \t"));
    return mine;
  }
  static std::string node_cpus() {
    cpu_set_t s;
    sched_getaffinity(0, sizeof s, &s);  // the test runs unbound: its mask is its cgroup's set
    std::string out;
    for (int c = 0; c < CPU_SETSIZE; ++c)
      if (CPU_ISSET(c, &s)) {
        int e = c;
        while (e + 1 < CPU_SETSIZE && CPU_ISSET(e + 1, &s)) ++e;
        out += (out.empty() ? "" : ",") + std::to_string(c) + (e > c ? "-" + std::to_string(e) : "");
        c = e;
      }
    return out;
  }
  static std::vector<std::string> first_column(const std::string& csv) {
    std::stringstream in(slurp(csv));
    std::string line;
    std::vector<std::string> out;
    std::getline(in, line);
    while (std::getline(in, line)) out.push_back(line.substr(0, line.find(',')));
    return out;
  }
};

TEST_F(LaunchRanks, TwoRanksLearnTogetherShowTheRanksTableAndStopCleanlyOnSigusr1) {
  const std::string dir = fresh("run");
  const pid_t mp = start(dir, {"--set", "sync_check_every=10"}, dir + ".out");
  auto control = attach_rank0(dir);
  ASSERT_TRUE(control);
  // The ranks table: both ranks, past the init burst, with one state hash.
  std::vector<ipc::RankRow> rows;
  ASSERT_TRUE(wait_until([&] {
    rows = control->ranks();
    return rows.size() == 2 && rows[0].updates > 150 && rows[1].updates == rows[0].updates;
  }, 120 * kSlow)) << slurp(dir + ".out");
  EXPECT_EQ(rows[0].rank, 0);
  EXPECT_EQ(rows[1].rank, 1);
  EXPECT_EQ(rows[0].param_hash, rows[1].param_hash);
  EXPECT_NE(rows[0].pid, rows[1].pid);
  EXPECT_GT(rows[1].agent_steps, 0u);
  EXPECT_EQ(control->block().ranks, 2u);
  // Rank 1's control block (its segments: the run id with -r1) holds the run's table too.
  const std::string id = *testing::find_run(dir);
  auto r1 = std::make_unique<ipc::Control>(
      ipc::Control::attach_any(id.substr(0, id.size() - 1) + "1", ipc::Access::kReadOnly));
  EXPECT_TRUE(wait_until([&] { return r1->ranks().size() == 2; }, 10 * kSlow));
  EXPECT_EQ(r1->block().rank, 1u);
  // Every rank collects its own experience: the actors' env seeds differ, and so do the lanes' first transitions.
  {
    ipc::Replay rep0 = ipc::Replay::attach_any(id, 0, ipc::Access::kReadOnly);
    ipc::Replay rep1 = ipc::Replay::attach_any(id.substr(0, id.size() - 1) + "1", 0, ipc::Access::kReadOnly);
    ASSERT_TRUE(wait_until([&] { return rep0.committed(0) > 8 && rep1.committed(0) > 8; }, 30 * kSlow));
    // The warm-up's uniform actions of slots 1..8 (slot 0 starts the episode): drawn from each actor's own seed.
    int same = 0;
    for (uint64_t k = 1; k <= 8; ++k) same += rep0.slot(0, k)->action[0] == rep1.slot(0, k)->action[0];
    EXPECT_EQ(same, 0) << "the ranks' lanes start with the same actions";
    const ipc::ProcessSlot* a0 = nullptr;
    const ipc::ProcessSlot* a1 = nullptr;
    for (const auto& p : control->block().procs)
      if (p.role.load() == static_cast<uint32_t>(ipc::Role::kActor)) a0 = &p;
    for (const auto& p : r1->block().procs)
      if (p.role.load() == static_cast<uint32_t>(ipc::Role::kActor)) a1 = &p;
    ASSERT_TRUE(a0 && a1);
    EXPECT_NE(a0->seed.load(), a1->seed.load());
  }
  // mpirun binds each of the 2 ranks to one core; every rank's learner gets the node's whole cpuset back.
  for (const auto& row : rows) EXPECT_EQ(cpus_of(row.pid), node_cpus()) << "rank " << row.rank << "'s learner";
  // The inspector shows it as `ranks` in --json.
  const auto r = testing::run_command(std::string(RCAC_INSPECT_BIN) + " " + id + " --json --interval 0.2");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["ranks"].size(), 2u) << r.out;
  EXPECT_EQ(j["num_ranks"], 2);
  EXPECT_EQ(j["ranks"][0]["param_hash"], j["ranks"][1]["param_hash"]);
  EXPECT_TRUE(j["ranks"][1].contains("heartbeat_s") && j["ranks"][1].contains("host"));
  // --list names the run's env steps beside the node's.
  const auto list = testing::run_command(std::string(RCAC_INSPECT_BIN) + " --list");
  EXPECT_NE(list.out.find(" env steps (this node "), std::string::npos) << list.out;
  EXPECT_NE(list.out.find(", rank 1 of 2)"), std::string::npos) << list.out;
  // Every node counts its share of the run's agent steps: the run's is the node's × 2.
  EXPECT_EQ(j["run_env_steps"].get<uint64_t>(), 2 * j["env_steps"].get<uint64_t>());
  // An evaluation first, then the clean stop that mpirun forwards to every rank.
  ASSERT_TRUE(wait_until([&] { return !control->evals().empty(); }, 120 * kSlow)) << slurp(dir + ".out");
  control.reset();
  r1.reset();
  kill(mp, SIGUSR1);
  EXPECT_EQ(wait_exit(mp, 60 * kSlow), 0) << slurp(dir + ".out");
  EXPECT_TRUE(wait_until([&] { return no_segments(dir); }, 10 * kSlow));
  // Rank 0 writes the run; rank 1 its logs and checkpoints, and no eval.csv or train.csv.
  for (const char* f : {"config.yaml", "eval.csv", "train.csv", "diagnostics.csv", "learner.log", "launch.log"})
    EXPECT_TRUE(fs::exists(dir + "/" + f)) << f;
  EXPECT_TRUE(fs::exists(dir + "/rank-1/learner.log"));
  EXPECT_FALSE(fs::exists(dir + "/rank-1/eval.csv") || fs::exists(dir + "/rank-1/train.csv") ||
               fs::exists(dir + "/rank-1/evaluator.log"));
  EXPECT_GT(newest_update(dir), 150);
  EXPECT_EQ(newest_update(dir), newest_update(dir + "/rank-1"));  // both stopped after the same update
  EXPECT_NE(slurp(dir + "/learner.log").find("stopped after"), std::string::npos);
  const std::string seeds0 = slurp(dir + "/actor-0.log"), seeds1 = slurp(dir + "/rank-1/actor-0.log");
  auto seed_of = [](const std::string& log) {
    const size_t at = log.find("env seed ");
    EXPECT_NE(at, std::string::npos) << "no 'env seed' line in:\n" << log;
    return at == std::string::npos ? std::string() : log.substr(at + 9, 10);
  };
  EXPECT_FALSE(seed_of(seeds0).empty());
  EXPECT_NE(seed_of(seeds0), seed_of(seeds1)) << seeds0 << seeds1;
}

TEST_F(LaunchRanks, AKilledRankStopsTheWholeRunAndResumeContinuesIt) {
  const std::string dir = fresh("kill");
  const pid_t mp = start(dir, {}, dir + ".out");
  auto control = attach_rank0(dir);
  ASSERT_TRUE(control);
  std::vector<ipc::RankRow> rows;
  // Past the checkpoints at updates 100 and 200 on both ranks (two are kept over several ranks).
  ASSERT_TRUE(wait_until([&] { return (rows = control->ranks()).size() == 2 && rows[1].updates > 230; }, 120 * kSlow))
      << slurp(dir + ".out");
  control.reset();
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(kill(static_cast<pid_t>(rows[1].pid), SIGKILL), 0);  // rank 1's learner
  const int status = wait_exit(mp, 60 * kSlow);
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_NE(status, 0);
  EXPECT_NE(status, -1) << "mpirun did not end within 60 s";
  EXPECT_LT(took, 60.0 * kSlow);
  const std::string out = slurp(dir + ".out");
  EXPECT_NE(out.find("rcac-launch (rank 1): the learner killed by signal SIGKILL"), std::string::npos) << out;
  EXPECT_NE(out.find("mpirun -np 2 rcac-launch --resume " + fs::absolute(dir).lexically_normal().string()),
            std::string::npos) << out;
  EXPECT_TRUE(wait_until([&] { return no_segments(dir); }, 40 * kSlow)) << "a rank's segments were left";
  EXPECT_EQ(newest_update(dir), newest_update(dir + "/rank-1"));
  // A rank killed between the ranks' checkpoints leaves them one apart: rank 1's newest removed (two are kept over
  // several ranks), the resume goes on from the newest update both hold.
  ASSERT_GE(learner::list_checkpoints(dir + "/rank-1").size(), 2u);
  const int64_t before = drop_newest(dir + "/rank-1");

  const pid_t again = testing::spawn_process(
      {RCAC_MPIEXEC, "--oversubscribe", "-np", "2", RCAC_LAUNCH_BIN, "--resume", dir}, dir + ".out2");
  control = attach_rank0(dir);
  ASSERT_TRUE(control);
  EXPECT_TRUE(wait_until([&] {
    rows = control->ranks();
    return rows.size() == 2 && rows[0].updates > static_cast<uint64_t>(before) + 30;
  }, 120 * kSlow)) << slurp(dir + ".out2");
  control.reset();
  kill(again, SIGUSR1);
  EXPECT_EQ(wait_exit(again, 60 * kSlow), 0) << slurp(dir + ".out2");
  EXPECT_NE(slurp(dir + ".out2").find("resuming from update " + std::to_string(before) +
                                      ", the newest checkpoint every rank holds"), std::string::npos)
      << slurp(dir + ".out2");
  EXPECT_GT(newest_update(dir), before);
  EXPECT_EQ(newest_update(dir), newest_update(dir + "/rank-1"));
  // The run's evaluations stay one ordered series across the resume.
  const auto steps = first_column(dir + "/eval.csv");
  for (size_t i = 1; i < steps.size(); ++i) EXPECT_LT(std::stoll(steps[i - 1]), std::stoll(steps[i])) << i;
  EXPECT_TRUE(no_segments(dir));
}

// Node-local run folders: each rank sees only its own (mpirun's two app contexts give the ranks different
// --run-dir paths, as two nodes' local disks would: rank 1 works in B/rank-1, and A/rank-1 never exists). The run
// goes, stops, and resumes from the newest update both ranks hold — agreed by the learners over MPI, each launcher
// reading its own folder only. Before, every launcher read every rank's folder and refused ("A/rank-1 does not
// exist or is not visible"), and rank 1 looked for B/config.yaml.
TEST_F(LaunchRanks, RanksInNodeLocalFoldersResumeFromTheUpdateTheyAgreeOn) {
  const std::string a = fresh("local_a"), b = fresh("local_b");
  auto two_nodes = [&](std::vector<std::string> first, std::vector<std::string> second, const std::string& out) {
    std::vector<std::string> argv = {RCAC_MPIEXEC, "--oversubscribe", "-np", "1", RCAC_LAUNCH_BIN};
    argv.insert(argv.end(), first.begin(), first.end());
    argv.insert(argv.end(), {":", "-np", "1", RCAC_LAUNCH_BIN});
    argv.insert(argv.end(), second.begin(), second.end());
    return testing::spawn_process(argv, out);
  };
  std::vector<std::string> fresh_a = {"--actors", "1", "--run-dir", a}, fresh_b = {"--actors", "1", "--run-dir", b};
  fresh_a.insert(fresh_a.end(), kTiny.begin(), kTiny.end());
  fresh_b.insert(fresh_b.end(), kTiny.begin(), kTiny.end());
  const pid_t mp = two_nodes(fresh_a, fresh_b, a + ".out");
  auto control = attach_rank0(a);
  ASSERT_TRUE(control);
  std::vector<ipc::RankRow> rows;
  ASSERT_TRUE(wait_until([&] { return (rows = control->ranks()).size() == 2 && rows[1].updates > 230; }, 120 * kSlow))
      << slurp(a + ".out");
  control.reset();
  kill(mp, SIGUSR1);
  ASSERT_EQ(wait_exit(mp, 60 * kSlow), 0) << slurp(a + ".out");
  EXPECT_FALSE(fs::exists(a + "/rank-1"));
  EXPECT_FALSE(fs::exists(b + "/config.yaml"));
  ASSERT_TRUE(fs::exists(b + "/rank-1/config.yaml"));
  ASSERT_EQ(newest_update(a), newest_update(b + "/rank-1"));
  // Rank 1 stopped before writing its last (its newest removed): the ranks must go back to the update both hold.
  ASSERT_GE(learner::list_checkpoints(b + "/rank-1").size(), 2u);
  const int64_t before = drop_newest(b + "/rank-1");
  ASSERT_LT(before, newest_update(a));

  const pid_t again = two_nodes({"--resume", a}, {"--resume", b}, a + ".out2");
  control = attach_rank0(a);
  ASSERT_TRUE(control) << slurp(a + ".out2");
  EXPECT_TRUE(wait_until([&] {
    rows = control->ranks();
    return rows.size() == 2 && rows[0].updates > static_cast<uint64_t>(before) + 30;
  }, 120 * kSlow)) << slurp(a + ".out2");
  control.reset();
  kill(again, SIGUSR1);
  EXPECT_EQ(wait_exit(again, 60 * kSlow), 0) << slurp(a + ".out2");
  const std::string out = slurp(a + ".out2");
  EXPECT_NE(out.find("rcac-launch: resuming from update " + std::to_string(before) +
                     ", the newest checkpoint every rank holds"), std::string::npos) << out;
  EXPECT_NE(slurp(b + "/rank-1/learner.log").find("(update " + std::to_string(before) + ")"), std::string::npos);
  EXPECT_GT(newest_update(a), before);
  EXPECT_EQ(newest_update(a), newest_update(b + "/rank-1"));
  EXPECT_FALSE(fs::exists(a + "/rank-1"));
  EXPECT_TRUE(no_segments(a) && no_segments(b));
  // A rank whose folder holds no checkpoint (a new node's disk): every rank says so and the job exits 2, agreed —
  // no MPI_Abort.
  const std::string away = b + "-away";
  fs::create_directories(away);
  for (const auto& f : learner::list_checkpoints(b + "/rank-1")) fs::rename(f, away + "/" + fs::path(f).filename().string());
  const pid_t none = two_nodes({"--resume", a}, {"--resume", b}, a + ".out3");
  EXPECT_EQ(wait_exit(none, 60 * kSlow), 2) << slurp(a + ".out3");
  const std::string out3 = slurp(a + ".out3");
  EXPECT_NE(out3.find("rcac-launch (rank 1): no update has an intact checkpoint in every rank's run folder (this "
                      "rank's holds 0)"), std::string::npos) << out3;
  EXPECT_NE(out3.find("rcac-launch: no update has an intact checkpoint in every rank's run folder"),
            std::string::npos) << out3;
  EXPECT_EQ(out3.find("MPI_ABORT"), std::string::npos) << out3;
  EXPECT_TRUE(no_segments(a) && no_segments(b));
}

// A run over two ranks ends with its final evaluation: rank 1 (no evaluator) no longer stops the learners when its
// actors are done, so rank 0's evaluator writes the row at the end. Before: eval.csv's only row was the first one,
// and rcac-compare's final statistics read it.
TEST_F(LaunchRanks, ARunOverTwoRanksEndsWithItsFinalEvaluation) {
  const std::string dir = fresh("final_eval");
  const pid_t mp = start(dir, {"--set", "num_env_steps=2400", "--set", "eval_every=100000"}, dir + ".out");
  ASSERT_EQ(wait_exit(mp, 180 * kSlow), 0) << slurp(dir + ".out");
  const auto steps = first_column(dir + "/eval.csv");
  ASSERT_GE(steps.size(), 2u) << slurp(dir + "/eval.csv") << slurp(dir + "/launch.log");
  EXPECT_GE(std::stoll(steps.back()), 2400) << slurp(dir + "/eval.csv");
  EXPECT_NE(slurp(dir + "/rank-1/launch.log").find("rank 0 ended the run at its end"), std::string::npos)
      << slurp(dir + "/rank-1/launch.log");
  EXPECT_TRUE(wait_until([&] { return no_segments(dir); }, 20 * kSlow));
}

// The docs' multi-node command, `mpirun --map-by node`, keeps mpirun's default one-core binding (it exports only a
// mapping policy, which the launcher took for a binding the user asked for: every rank's processes on one CPU), and
// `mpirun -np 1` binds its one rank too (the launcher widened only over several ranks). Both now give every learner
// the node's CPUs, and the launch log says so.
TEST_F(LaunchRanks, MapByNodeAndOneRankGetEveryCpuOfTheNode) {
  if (node_cpus().find_first_of(",-") == std::string::npos) GTEST_SKIP() << "one CPU: nothing to widen";
  struct Case {
    const char* name;
    std::vector<std::string> mpirun;
    size_t ranks;
  };
  for (const Case& k : {Case{"mapbynode", {"--map-by", "node", "-np", "2"}, 2}, Case{"np1", {"-np", "1"}, 1}}) {
    SCOPED_TRACE(k.name);
    const std::string dir = fresh(k.name);
    std::vector<std::string> argv = {RCAC_MPIEXEC, "--oversubscribe"};
    argv.insert(argv.end(), k.mpirun.begin(), k.mpirun.end());
    argv.insert(argv.end(), {RCAC_LAUNCH_BIN, "--actors", "1", "--run-dir", dir});
    argv.insert(argv.end(), kTiny.begin(), kTiny.end());
    const pid_t mp = testing::spawn_process(argv, dir + ".out");
    std::optional<std::string> id;
    ASSERT_TRUE(wait_until([&] { return (id = testing::find_run(dir)).has_value(); }, 90 * kSlow)) << slurp(dir + ".out");
    auto control = std::make_unique<ipc::Control>(ipc::Control::attach_any(*id, ipc::Access::kReadOnly));
    std::vector<uint64_t> learners;
    ASSERT_TRUE(wait_until([&] {
      learners.clear();
      if (k.ranks > 1) {
        for (const auto& row : control->ranks()) learners.push_back(row.pid);
      } else {
        for (const auto& p : control->block().procs)
          if (p.role.load() == static_cast<uint32_t>(ipc::Role::kLearner) && p.pid.load() > 0) learners.push_back(p.pid.load());
      }
      return learners.size() == k.ranks;
    }, 120 * kSlow)) << slurp(dir + ".out");
    for (uint64_t pid : learners) EXPECT_EQ(cpus_of(pid), node_cpus()) << "learner " << pid;
    EXPECT_NE(slurp(dir + "/launch.log").find("widened to the node's cpuset"), std::string::npos)
        << slurp(dir + "/launch.log");
    control.reset();
    kill(mp, SIGUSR1);
    EXPECT_EQ(wait_exit(mp, 60 * kSlow), 0) << slurp(dir + ".out");
    EXPECT_TRUE(wait_until([&] { return no_segments(dir); }, 20 * kSlow));
  }
}

// One rank's failure ends the run within 60 s, exit ≠ 0, no segment left: a NaN reward on rank 1 alone (seen by
// both ranks in the same update's mean: both learners stop, status 3), and a checkpoint write that fails on rank 1
// alone (its learner ends the job through MPI_Abort; the segment guards remove every node's segments). The fault
// switches are the tests' own (learner/test_faults.h).
TEST_F(LaunchRanks, OneRanksFailureEndsTheRun) {
  struct Case {
    const char* name;
    const char* var;
    const char* value;
  };
  for (const Case& k : {Case{"nan", "RCAC_TEST_FAULT_NAN_REWARD", "1@150"},
                        Case{"ckpt", "RCAC_TEST_FAULT_CHECKPOINT", "rank-1@100"}}) {
    SCOPED_TRACE(k.name);
    const std::string dir = fresh(std::string("fault_") + k.name);
    setenv(k.var, k.value, 1);
    const auto t0 = std::chrono::steady_clock::now();
    const pid_t mp = start(dir, {}, dir + ".out");
    unsetenv(k.var);
    const int status = wait_exit(mp, 120 * kSlow);
    const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_NE(status, 0) << slurp(dir + ".out");
    // The NaN is seen by both ranks in one update's mean: both stop with the agreed status 3, which mpirun returns.
    if (std::string(k.name) == "nan") {
      EXPECT_EQ(status, 3) << slurp(dir + ".out");
    }
    EXPECT_NE(status, -1) << "mpirun did not end: " << slurp(dir + ".out");
    if (status == -1) kill(mp, SIGKILL), wait_exit(mp, 10 * kSlow);
    EXPECT_LT(took, 90.0 * kSlow);  // the init burst (100 updates) and the run up to the fault included
    EXPECT_TRUE(wait_until([&] { return no_segments(dir); }, 40 * kSlow)) << "a rank's segments were left";
    const std::string l0 = slurp(dir + "/learner.log"), l1 = slurp(dir + "/rank-1/learner.log");
    if (std::string(k.name) == "nan") {
      EXPECT_NE(l0.find("(the ranks' mean) is not finite"), std::string::npos) << l0;
      EXPECT_NE(l1.find("this rank's reward"), std::string::npos) << l1;
    } else {
      EXPECT_NE(l1.find("RCAC_TEST_FAULT_CHECKPOINT"), std::string::npos) << l1;
    }
  }
}

// tools/rcac-mpirun: a terminal's Ctrl-C (SIGINT to the command's process group) is the run's clean stop — exit 0
// with every rank's final checkpoint — where mpirun's own would abort the job.
TEST_F(LaunchRanks, CtrlCOnRcacMpirunStopsEveryRankCleanly) {
  const std::string dir = fresh("ctrlc");
  std::vector<std::string> argv = {RCAC_SOURCE_DIR "/tools/rcac-mpirun", "--oversubscribe", "-np", "2",
                                   RCAC_LAUNCH_BIN, "--actors", "1", "--run-dir", dir};
  argv.insert(argv.end(), kTiny.begin(), kTiny.end());
  setenv("RCAC_MPIRUN", RCAC_MPIEXEC, 1);
  const pid_t pid = testing::spawn_process(argv, dir + ".out", true);
  unsetenv("RCAC_MPIRUN");
  auto control = attach_rank0(dir);
  ASSERT_TRUE(control);
  ASSERT_TRUE(wait_until([&] {
    const auto rows = control->ranks();
    return rows.size() == 2 && rows[0].updates > 120;
  }, 120 * kSlow)) << slurp(dir + ".out");
  control.reset();
  ASSERT_EQ(kill(-pid, SIGINT), 0);  // the whole foreground group, as a terminal does
  EXPECT_EQ(wait_exit(pid, 60 * kSlow), 0) << slurp(dir + ".out");
  for (const std::string& d : {dir, dir + "/rank-1"})
    EXPECT_NE(slurp(d + "/learner.log").find("checkpoint (stop)"), std::string::npos) << d;
  EXPECT_EQ(newest_update(dir), newest_update(dir + "/rank-1"));
  EXPECT_TRUE(wait_until([&] { return no_segments(dir); }, 20 * kSlow));
}

TEST_F(LaunchRanks, RefusesABatchThatDoesNotSplitAnotherConfigOnARankAndAnotherRankCount) {
  const std::string a = fresh("batch");
  const pid_t p = start(a, {"--set", "batch_size=7"}, a + ".out");
  EXPECT_NE(wait_exit(p, 60 * kSlow), 0);
  EXPECT_NE(slurp(a + ".out").find("key 'batch_size': 7 does not split over 2 ranks"), std::string::npos)
      << slurp(a + ".out");

  // Rank 1 with another learning rate (MPMD: one rank per program).
  const std::string b = fresh("config");
  std::vector<std::string> argv = {RCAC_MPIEXEC, "--oversubscribe", "-np", "1", RCAC_LAUNCH_BIN, "--actors", "1",
                                   "--run-dir", b};
  argv.insert(argv.end(), kTiny.begin(), kTiny.end());
  argv.insert(argv.end(), {":", "-np", "1", RCAC_LAUNCH_BIN, "--actors", "1", "--run-dir", b});
  argv.insert(argv.end(), kTiny.begin(), kTiny.end());
  argv.insert(argv.end(), {"--set", "critic_lr=0.002"});
  const pid_t q = testing::spawn_process(argv, b + ".out");
  EXPECT_NE(wait_exit(q, 120 * kSlow), 0);
  const std::string why = slurp(b + "/learner.log") + slurp(b + "/rank-1/learner.log");
  EXPECT_NE(why.find("the configuration differs from rank 0's on rank(s) 1: 'critic_lr' is 0.002 on rank 1, 0.001 "
                     "on rank 0"), std::string::npos) << why << slurp(b + ".out");
  EXPECT_TRUE(wait_until([&] { return no_segments(b); }, 40 * kSlow));

  // A finished 2-rank run resumed by a plain rcac-launch.
  const std::string c = fresh("count");
  const pid_t r = start(c, {"--seconds", "6"}, c + ".out");
  ASSERT_EQ(wait_exit(r, 120 * kSlow), 0) << slurp(c + ".out");
  const auto plain = testing::run_command(std::string(RCAC_LAUNCH_BIN) + " --resume " + c + " --seconds 5 2>&1");
  EXPECT_EQ(plain.status, 2) << plain.out;
  EXPECT_NE(plain.out.find("was made by a run over 2 ranks, this one has 1: resume it with mpirun -np 2"),
            std::string::npos) << plain.out;
}

}  // namespace
}  // namespace rcac
