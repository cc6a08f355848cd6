// learner_process_test.cpp — rcac-learner as a real process on real segments, with this test playing the actor:
// nothing before init_steps transitions, the init burst, then the replay ratio; weights published and loadable by
// the actor-side Policy; statistics in the control block; a clean stop with a checkpoint; a clear exit for a run
// whose segments do not exist.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "common/config.h"
#include "common/numpy_random.h"
#include "common/policy.h"
#include "ipc/control.h"
#include "ipc/limiter.h"
#include "ipc/replay.h"
#include "ipc/weight_board.h"
#include "learner/checkpoint.h"
#include "tests/tools/run_command.h"

namespace rcac {
namespace {

namespace fs = std::filesystem;

pid_t spawn_learner(const std::string& run_dir, const std::string& run_id) {
  const pid_t pid = fork();
  if (pid == 0) {
    setenv("OMP_NUM_THREADS", "1", 1);
    execl(RCAC_LEARNER_BIN, RCAC_LEARNER_BIN, "--run-dir", run_dir.c_str(), "--run-id", run_id.c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

using testing::wait_until;

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(LearnerProcess, WaitsBurstsFollowsTheRatioPublishesAndStopsWithACheckpoint) {
  TrainConfig c;
  apply_file(c, std::string(RCAC_SOURCE_DIR) + "/configs/defaults.yaml", true);
  c.mode = "rcac", c.image_size = 16, c.num_filters = 4, c.feature_dim = 4, c.hidden_dim = 16, c.batch_size = 4;
  c.replay_capacity = 400, c.init_steps = 30, c.actors = 1, c.train_log_every = 5, c.checkpoint_every = 0;
  c.threads = 1, c.replay_slack = 2;
  const std::string run_id = "lp" + std::to_string(::getpid());
  const std::string dir = ::testing::TempDir() + "/learner_process";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir + "/config.yaml") << to_yaml(c);
  const uint64_t hash = config_hash(c);
  ipc::ControlConfig ctl;
  ctl.run_id = run_id, ctl.config_hash = hash, ctl.limiter = {1.0, 30, 2};
  ipc::Control control = ipc::Control::create(ctl);
  ipc::Replay replay = ipc::Replay::create({run_id, hash, 1, 400, 16, 16, 3, 2, 0});
  Policy policy(c, 0, 2);
  ipc::WeightBoard board = ipc::WeightBoard::create({run_id, hash, policy.floats(), ipc::kRunWeightBuffers, ipc::SegmentKind::kWeights, true});
  const pid_t pid = spawn_learner(dir, run_id);
  ipc::ControlBlock& cb = control.block();

  ASSERT_TRUE(wait_until([&] { return board.latest_version() >= 1; }, 60)) << "initial weights not published";
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(cb.updates.load(), 0u) << "no update before init_steps transitions";

  ipc::ReplayRatioLimiter limiter(cb);
  ipc::LaneWriter writer(replay, 0);
  NumpyRandomState rng(1);
  std::vector<uint8_t> frame(3 * 16 * 16);
  float action[2];
  auto act = [&](int step) {
    ASSERT_TRUE(limiter.wait_for_step(20'000'000)) << "actor blocked at step " << step;
    for (auto& p : frame) p = static_cast<uint8_t>(rng.random_sample() * 256);
    action[0] = static_cast<float>(rng.uniform(-1, 1)), action[1] = static_cast<float>(rng.uniform(-1, 1));
    writer.append(frame.data(), action, static_cast<float>(rng.random_sample()), step % 25 == 0);
    limiter.step_done();
  };
  for (int s = 0; s < 31; ++s) act(s);  // step 0 is an episode's first frame: 30 transitions
  ASSERT_TRUE(wait_until([&] { return cb.updates.load() >= 30; }, 60)) << "no init burst";
  for (int s = 31; s < 60; ++s) act(s);
  ASSERT_TRUE(wait_until([&] { return cb.updates.load() >= 58; }, 60));
  // The ratio: updates never run ahead of 30 (burst) + one per agent step after init_steps.
  EXPECT_LE(cb.updates.load(), limiter.allowed_updates(cb.agent_steps.load()));

  EXPECT_GT(board.latest_version(), 30u);
  ipc::WeightSnapshot snap(board);
  ASSERT_TRUE(snap.refresh());
  policy.load(snap.weights());
  float a[2];
  std::vector<uint8_t> stacked(9 * 16 * 16, 100);
  policy.act(a, stacked.data(), nullptr, true, nullptr);
  EXPECT_TRUE(std::abs(a[0]) <= 1 && std::abs(a[1]) <= 1);
  EXPECT_GT(cb.learner.critic_loss.load(), 0.0);
  EXPECT_GT(cb.learner.rae_loss.load(), 0.0);
  EXPECT_GT(cb.learner.rcure_max.load(), 0.0);
  EXPECT_TRUE(std::isfinite(cb.learner.alpha.load()));
  bool found = false;
  for (const auto& p : cb.procs)
    if (p.pid.load() == pid) found = p.role.load() == static_cast<uint32_t>(ipc::Role::kLearner);
  EXPECT_TRUE(found) << "learner slot in the control block";

  control.request_stop();
  int st = 0;
  ASSERT_EQ(waitpid(pid, &st, 0), pid);
  ASSERT_TRUE(WIFEXITED(st));
  EXPECT_EQ(WEXITSTATUS(st), 0) << slurp(dir + "/learner.log");
  const auto ckpts = learner::list_checkpoints(dir);
  ASSERT_FALSE(ckpts.empty());
  // The sampler's RNG is part of the checkpoint (as rcac-train's is), so a resumed run samples as an
  // uninterrupted one would: a state that loads, and not the fresh seed's (≈ 60 batches were drawn).
  const learner::Blobs saved = learner::read_checkpoint(ckpts[0]);
  ASSERT_TRUE(saved.count("run.sampler_rng")) << "no sampler state in the learner's checkpoint";
  ipc::ReplaySampler fresh(replay, static_cast<uint64_t>(c.seed) * 0x9E3779B97F4A7C15ULL + 11), restored(replay, 0);
  restored.set_rng_state(saved.at("run.sampler_rng"));
  EXPECT_NE(restored.rng_state(), fresh.rng_state());
  EXPECT_NE(slurp(dir + "/train.csv").find("\n5,"), std::string::npos);
  EXPECT_NE(slurp(dir + "/learner.log").find("learner stopped"), std::string::npos);
  for (auto k : {ipc::SegmentKind::kControl, ipc::SegmentKind::kReplay, ipc::SegmentKind::kWeights})
    ipc::Segment::remove(run_id, k);
}

TEST(LearnerProcess, MissingSegmentsGiveAClearErrorAndExitStatus) {
  TrainConfig c;
  apply_file(c, std::string(RCAC_SOURCE_DIR) + "/configs/defaults.yaml", true);
  const std::string dir = ::testing::TempDir() + "/learner_missing";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir + "/config.yaml") << to_yaml(c);
  const pid_t pid = spawn_learner(dir, "no-such-run");
  int st = 0;
  waitpid(pid, &st, 0);
  ASSERT_TRUE(WIFEXITED(st));
  EXPECT_EQ(WEXITSTATUS(st), 4);
  EXPECT_NE(slurp(dir + "/learner.log").find("no-such-run"), std::string::npos);
}

}  // namespace
}  // namespace rcac
