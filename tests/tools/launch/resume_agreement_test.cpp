// resume_agreement_test.cpp — the ranks' resume agreement over real pipes and real checkpoint files, the learner's
// side in a thread and the other ranks emulated by the collective: the newest update every rank holds (a torn file
// of this rank's skipped), told to the launcher and started on its "go"; a launcher refusing after the agreement,
// here or on another rank, and no common update (both ends agreed), and a learner that ends without a word.
#include "tools/launch/resume_agreement.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <climits>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "common/config.h"
#include "learner/blob_io.h"
#include "learner/checkpoint.h"

namespace rcac::tools {
namespace {

namespace fs = std::filesystem;

std::string fresh(const std::string& name, const std::vector<int64_t>& updates) {
  const std::string d = ::testing::TempDir() + "/resume_agreement_" + name + "_" + std::to_string(::getpid());
  fs::remove_all(d);
  fs::create_directories(d);
  for (int64_t u : updates) {
    learner::Blobs b;
    learner::put_pod(b, "counter", u);
    learner::write_checkpoint(d, u, b, 10);
  }
  return d;
}

// The collective as the other ranks answer it: the min of this rank's value and theirs, each of them giving its
// newest update ≤ the previous round's result (common_checkpoint's protocol) until the rounds agree, then its
// launcher's go (1) or no (0).
struct OtherRanks {
  std::vector<std::vector<int64_t>> held;
  int64_t go = 1;
  int64_t last = INT64_MAX;
  bool agreed = false;
  int64_t operator()(int64_t mine) {
    if (agreed) return std::min(mine, go);
    int64_t m = mine;
    for (const auto& h : held) {
      int64_t best = -1;
      for (int64_t u : h)
        if (u <= last) best = std::max(best, u);
      m = std::min(m, best);
    }
    agreed = m == last;
    return last = m;
  }
};

struct Side {
  int64_t result = 99;
  std::string why;
};

TEST(ResumeAgreement, TheNewestUpdateEveryRankHoldsIsToldAndTheLearnerStartsOnGo) {
  const std::string d = fresh("agreed", {100, 200, 300});
  // This rank's newest is torn (a rank killed while writing it): skipped, so 200 is the newest every rank holds.
  fs::resize_file(learner::list_checkpoints(d).front(), 20);
  OtherRanks others{{{100, 200, 300}, {200, 300}}};
  AgreementPipes p = make_agreement_pipes();
  Side learner;
  std::thread t([&] {
    learner.result = agree_resume_update(d, p.learner_in, p.learner_out, std::ref(others), &learner.why);
  });
  const int64_t u = wait_for_agreed_update(p.from_learner, [] { return true; });
  EXPECT_EQ(u, 200);
  tell_learner(p, true);
  EXPECT_TRUE(every_rank_started(p, [] { return true; }));  // before the launcher starts any actor
  t.join();
  EXPECT_EQ(learner.result, 200) << learner.why;
  close_pipes(p);
}

// A launcher that refuses after the agreement (its checkpoint of another rank count, a full /dev/shm), here or on
// another rank: every learner ends at the same point (-1, an agreed exit: no MPI_Abort banner for a refusal).
TEST(ResumeAgreement, ALauncherThatRefusesAfterTheAgreementEndsEveryRankTheSameWay) {
  for (const bool here : {true, false}) {
    const std::string d = fresh(here ? "refused_here" : "refused_there", {100, 200});
    OtherRanks others{{{100, 200}}, here ? 1 : 0};
    AgreementPipes p = make_agreement_pipes();
    Side learner;
    std::thread t([&] {
      learner.result = agree_resume_update(d, p.learner_in, p.learner_out, std::ref(others), &learner.why);
    });
    EXPECT_EQ(wait_for_agreed_update(p.from_learner, [] { return true; }), 200);
    tell_learner(p, !here);
    // Where this launcher said "go", it hears that another rank refused, before it starts anything.
    if (!here) EXPECT_FALSE(every_rank_started(p, [] { return true; }));
    t.join();
    close_pipes(p);
    EXPECT_EQ(learner.result, -1) << here;
    EXPECT_NE(learner.why.find(std::string(here ? "this rank's" : "another rank's") +
                               " launcher did not start the run after the ranks agreed on update 200"),
              std::string::npos) << learner.why;
  }
}

TEST(ResumeAgreement, NoUpdateEveryRankHoldsIsRefusedOnBothSides) {
  const std::string d = fresh("none", {100, 200});
  OtherRanks others{{{300}}};
  AgreementPipes p = make_agreement_pipes();
  Side learner;
  std::thread t([&] {
    learner.result = agree_resume_update(d, p.learner_in, p.learner_out, std::ref(others), &learner.why);
  });
  std::string refused;
  try {
    wait_for_agreed_update(p.from_learner, [] { return true; });
  } catch (const ConfigError& e) {
    refused = e.what();
  }
  t.join();
  tell_learner(p, false);  // its reader is gone: no SIGPIPE
  close_pipes(p);
  EXPECT_NE(refused.find("no update has an intact checkpoint in every rank's run folder (this rank's holds 2)"),
            std::string::npos) << refused;
  EXPECT_EQ(learner.result, -1);  // every rank ends here: the agreed end, no MPI_Abort
}

TEST(ResumeAgreement, ALearnerThatEndsWithoutAWordIsAnError) {
  AgreementPipes p = make_agreement_pipes();
  close_learner_ends(p);  // as a learner that died in MPI_Init leaves them
  std::string err;
  try {
    wait_for_agreed_update(p.from_learner, [] { return true; });
  } catch (const ConfigError&) {
    err = "ConfigError";
  } catch (const std::runtime_error& e) {
    err = e.what();
  }
  tell_learner(p, false);  // its reader is gone: no SIGPIPE
  close_pipes(p);
  EXPECT_NE(err.find("the learner ended before the ranks agreed"), std::string::npos) << err;
  // A learner still alive but silent: `alive` saying no ends the wait too.
  AgreementPipes q = make_agreement_pipes();
  int asked = 0;
  EXPECT_THROW(wait_for_agreed_update(q.from_learner, [&] { return ++asked < 3; }), std::runtime_error);
  EXPECT_EQ(asked, 3);
  // A line written just before the writer ended is still read, however late `alive` noticed.
  AgreementPipes w = make_agreement_pipes();
  ASSERT_EQ(::write(w.learner_out, "update 42\n", 10), 10);
  EXPECT_EQ(wait_for_agreed_update(w.from_learner, [] { return false; }), 42);
  close_pipes(q);
  close_pipes(w);
}

}  // namespace
}  // namespace rcac::tools
