// early_learner_test.cpp — rcac-launch's side of the resume agreement with a real child process (a bash script in
// the learner's place, given the same --resume-agree IN,OUT): the agreed update read and "go" handed over once every
// rank started; another rank's refusal heard before anything starts; a learner that ends without a word reported
// with its exit status (LearnerGone, not a refusal); a launcher that refuses says "no" and reaps the learner.
#include "tools/launch/early_learner.h"

#include <gtest/gtest.h>

#include "common/config.h"
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace rcac::tools {
namespace {

namespace fs = std::filesystem;

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A stand-in learner: bash -c SCRIPT, then (added by EarlyLearner) --resume-agree IN,OUT as $0 and $1.
struct Fake {
  std::string dir, heard;
  explicit Fake(const std::string& name) {
    dir = ::testing::TempDir() + "/early_learner_" + name + "_" + std::to_string(::getpid());
    fs::remove_all(dir);
    fs::create_directories(dir);
    heard = dir + "/heard";
  }
  std::vector<std::string> argv(const std::string& body) const {
    // IN and OUT from "$1"; what the launcher answers goes to `heard`.
    return {"/bin/bash", "-c", "in=${1%,*}; out=${1#*,}; " + body};
  }
  std::string out() const { return dir + "/learner.out"; }
};

TEST(EarlyLearner, TheAgreedUpdateIsReadAndGoHandsTheLearnerOver) {
  Fake f("go");
  EarlyLearner e(f.argv("echo 'update 700' >&$out; read -r answer <&$in; echo \"$answer\" > " + f.heard +
                        "; echo started >&$out"),
                 f.out());
  EXPECT_EQ(e.agreed_update(), 700);
  const pid_t pid = e.go();
  ASSERT_GT(pid, 0);
  int st = 0;
  ASSERT_EQ(::waitpid(pid, &st, 0), pid);
  EXPECT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0);
  EXPECT_EQ(slurp(f.heard), "go\n");
}

// Another rank's launcher refused after the agreement: this launcher hears it from its learner before it starts
// anything (a refusal, exit 2 on every rank), and the learner, which ends with the others, is reaped.
TEST(EarlyLearner, AnotherRanksRefusalIsHeardBeforeAnythingStarts) {
  Fake f("there");
  {
    EarlyLearner e(f.argv("echo 'update 9' >&$out; read -r answer <&$in; echo stopped >&$out; exit 2"), f.out());
    EXPECT_EQ(e.agreed_update(), 9);
    std::string what;
    try {
      e.go();
    } catch (const ConfigError& c) {
      what = c.what();
    }
    EXPECT_NE(what.find("another rank's launcher did not start the run after the ranks agreed on update 9"),
              std::string::npos) << what;
  }
  EXPECT_EQ(::waitpid(-1, nullptr, WNOHANG), -1);
}

TEST(EarlyLearner, ALearnerThatEndsWithoutAWordIsReportedWithItsStatus) {
  Fake f("gone");
  EarlyLearner e(f.argv("echo 'MPI_Init failed' >&2; exit 3"), f.out());
  std::string what;
  try {
    e.agreed_update();
  } catch (const EarlyLearner::LearnerGone& g) {
    what = g.what();
  }
  EXPECT_NE(what.find("the learner ended before the ranks agreed on the update to resume from (exit status 3)"),
            std::string::npos) << what;
  EXPECT_NE(what.find(f.out()), std::string::npos) << what;
  EXPECT_NE(slurp(f.out()).find("MPI_Init failed"), std::string::npos);
}

TEST(EarlyLearner, ALauncherThatRefusesSaysNoAndReapsTheLearner) {
  Fake f("no");
  {
    EarlyLearner e(f.argv("echo 'update 5' >&$out; read -r answer <&$in; echo \"$answer\" > " + f.heard + "; exit 2"),
                   f.out());
    EXPECT_EQ(e.agreed_update(), 5);
    // The launcher refuses (its checkpoint's rank count, say): the EarlyLearner goes out of scope without go().
  }
  EXPECT_EQ(slurp(f.heard), "no\n");
  // Reaped: no child of this test is left.
  EXPECT_EQ(::waitpid(-1, nullptr, WNOHANG), -1);
}

}  // namespace
}  // namespace rcac::tools
