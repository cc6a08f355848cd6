// launch_resume_test.cpp — where a launched run resumes from, on checkpoint files written here: the newest update
// every rank's folder holds, a rank folder that is not visible or no common update refused with what is wrong, and
// a node's resume state refusing rcac-train's checkpoints and another rank count.
#include "tools/launch/launch_resume.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "learner/blob_io.h"
#include "learner/checkpoint.h"

namespace rcac::tools {
namespace {

namespace fs = std::filesystem;

std::string fresh(const std::string& name) {
  const std::string d = ::testing::TempDir() + "/launch_resume_" + name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void checkpoints(const std::string& dir, const std::vector<int64_t>& updates) {
  for (int64_t u : updates) {
    learner::Blobs b;
    learner::put_pod(b, "counter", u);
    learner::write_checkpoint(dir, u, b, 10);
  }
}

std::string config_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(LaunchResume, TheNewestUpdateEveryRanksFolderHolds) {
  const std::string d = fresh("common");
  checkpoints(d, {100, 200, 300});
  checkpoints(d + "/rank-1", {100, 200});
  checkpoints(d + "/rank-2", {200, 300});
  EXPECT_EQ(common_resume_update(d, 3), 200);
  EXPECT_EQ(common_resume_update(d, 1), -1);  // one rank: its own newest, decided elsewhere
  checkpoints(d + "/rank-3", {300});
  EXPECT_NE(config_error([&] { common_resume_update(d, 4); }).find("no update has a checkpoint in every rank's"),
            std::string::npos);
  EXPECT_NE(config_error([&] { common_resume_update(d, 5); }).find(d + "/rank-4 does not exist or is not visible"),
            std::string::npos);
}

TEST(LaunchResume, ACheckpointOfRcacTrainOrOfAnotherRankCountIsRefused) {
  const std::string d = fresh("state");
  TrainConfig c;
  learner::Blobs b;
  b["config"] = to_yaml(c);
  learner::put_pod(b, "learner.updates", int64_t{50});
  learner::write_checkpoint(d, 50, b, 10);  // as rcac-train writes: no run.agent_steps
  std::vector<std::string> warned;
  const auto warn = [&](const std::string& m) { warned.push_back(m); };
  EXPECT_NE(config_error([&] { read_resume_state(c, d, 1, -1, warn); }).find("written by rcac-train"),
            std::string::npos);
  learner::put_pod(b, "run.agent_steps", uint64_t{400});
  learner::put_pod(b, "run.ranks", int64_t{2});
  learner::write_checkpoint(d, 60, b, 10);
  EXPECT_NE(config_error([&] { read_resume_state(c, d, 1, -1, warn); }).find("made by a run over 2 ranks, this one has 1"),
            std::string::npos);
  const ResumeState r = read_resume_state(c, d, 2, -1, warn);
  EXPECT_EQ(r.agent_steps, 400u);
  EXPECT_EQ(r.updates, 50u);
  EXPECT_TRUE(r.replay.empty());
  EXPECT_FALSE(warned.empty());  // no replay file: said, and the replay refills
}

}  // namespace
}  // namespace rcac::tools
