// launch_resume_test.cpp — a node's resume state, on checkpoint files written here: rcac-train's checkpoints and
// another rank count refused with what is wrong. (Over several ranks the update comes from the ranks' agreement:
// resume_agreement_test.cpp.)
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

std::string config_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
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
