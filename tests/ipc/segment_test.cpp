// segment_test.cpp — segments are created 0600, attach checks every header field with its own error (layout
// version, run id, record sizes, config hash), a dead creator makes a segment Stale (reported, and removable),
// a live one makes a second create fail, and read-only attach cannot write.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <boost/interprocess/mapped_region.hpp>
#include <boost/interprocess/shared_memory_object.hpp>
#include <csignal>
#include <cstring>
#include <set>
#include <string>
#include <vector>

#include "ipc/segment.h"
#include "tests/ipc/pattern.h"

namespace rcac::ipc {
namespace {

SegmentSpec spec_for(const std::string& run) {
  SegmentSpec s;
  s.run_id = run;
  s.kind = SegmentKind::kWeights;
  s.layout_version = 3;
  s.config_hash = 0xabcdef;
  s.record_sizes = {64, 128, 0, 0, 0, 0};
  s.payload_bytes = 4096;
  return s;
}

SegmentError::Code attach_error(const SegmentSpec& s, std::string* msg = nullptr) {
  try {
    Segment::attach(s, Access::kReadOnly);
  } catch (const SegmentError& e) {
    if (msg) *msg = e.what();
    return e.code;
  }
  return SegmentError::Code::kSystem;
}

class SegmentTest : public ::testing::Test {
 protected:
  std::string run = testing::unique_run("segtest");
  void TearDown() override { Segment::remove(run, SegmentKind::kWeights); }
};

TEST_F(SegmentTest, IsCreatedWithMode0600AndAttachesWhenEverythingMatches) {
  Segment s = Segment::create(spec_for(run));
  s.mark_ready();
  struct stat st;
  ASSERT_EQ(::stat(("/dev/shm/" + Segment::name(run, SegmentKind::kWeights)).c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  Segment a = Segment::attach(spec_for(run), Access::kReadOnly);
  EXPECT_EQ(a.header().creator_pid, ::getpid());
  EXPECT_EQ(a.payload_bytes(), 4096u);
}

// A read-only attach maps the segment without write permission: a store through it faults (in a child process,
// so the fault is the child's), and the byte stays as the creator wrote it. A read-write attach of the same
// segment writes fine, so the fault comes from the mapping's protection and not from the store itself.
TEST_F(SegmentTest, AReadOnlyAttachCannotWrite) {
  Segment s = Segment::create(spec_for(run));
  s.mark_ready();
  static_cast<char*>(s.payload())[100] = 42;
  auto store_in_child = [&](Access access) {
    const pid_t pid = ::fork();
    if (pid == 0) {
      Segment a = Segment::attach(spec_for(run), access);
      static_cast<volatile char*>(a.payload())[100] = 7;
      ::_exit(0);
    }
    int status = 0;
    ::waitpid(pid, &status, 0);
    return status;
  };
  const int ro = store_in_child(Access::kReadOnly);
  EXPECT_FALSE(WIFEXITED(ro) && WEXITSTATUS(ro) == 0) << "a store through a read-only attach went through";
  if (WIFSIGNALED(ro)) {
    EXPECT_EQ(WTERMSIG(ro), SIGSEGV);  // under ASan the child reports the SEGV and exits 1
  }
  EXPECT_EQ(static_cast<char*>(s.payload())[100], 42);
  const int rw = store_in_child(Access::kReadWrite);
  EXPECT_TRUE(WIFEXITED(rw) && WEXITSTATUS(rw) == 0);
  EXPECT_EQ(static_cast<char*>(s.payload())[100], 7);
}

TEST_F(SegmentTest, AnotherLayoutVersionIsItsOwnErrorNamingBothVersions) {
  Segment::create(spec_for(run)).mark_ready();
  auto want = spec_for(run);
  want.layout_version = 4;
  std::string msg;
  EXPECT_EQ(attach_error(want, &msg), SegmentError::Code::kLayoutVersion);
  EXPECT_NE(msg.find("layout version is 3, expected 4"), std::string::npos) << msg;
}

TEST_F(SegmentTest, AHeaderNamingAnotherRunIsAWrongRunIdError) {
  Segment s = Segment::create(spec_for(run));
  s.mark_ready();
  {  // rewrite the header's run id through a second read-write mapping, as a foreign writer would
    namespace bip = boost::interprocess;
    bip::shared_memory_object shm(bip::open_only, Segment::name(run, SegmentKind::kWeights).c_str(), bip::read_write);
    bip::mapped_region region(shm, bip::read_write);
    auto* h = static_cast<SegmentHeader*>(region.get_address());
    std::strcpy(h->run_id, "someone-else");
  }
  std::string msg;
  EXPECT_EQ(attach_error(spec_for(run), &msg), SegmentError::Code::kRunId);
  EXPECT_NE(msg.find("someone-else"), std::string::npos) << msg;
  EXPECT_EQ(attach_error(spec_for(run + "x")), SegmentError::Code::kNotFound);
}

TEST_F(SegmentTest, RecordSizesAndConfigHashAreChecked) {
  Segment::create(spec_for(run)).mark_ready();
  auto sizes = spec_for(run);
  sizes.record_sizes[1] = 256;
  std::string msg;
  EXPECT_EQ(attach_error(sizes, &msg), SegmentError::Code::kRecordSize);
  EXPECT_NE(msg.find("record size 1 is 128, expected 256"), std::string::npos) << msg;
  auto hash = spec_for(run);
  hash.config_hash = 1;
  EXPECT_EQ(attach_error(hash), SegmentError::Code::kConfigHash);
}

TEST_F(SegmentTest, ASegmentWhoseCreatorDiedIsStaleAndCanBeRemoved) {
  const pid_t child = ::fork();
  if (child == 0) {
    try {
      Segment::create(spec_for(run)).mark_ready();
    } catch (...) {
      ::_exit(1);
    }
    ::_exit(0);  // leaves the segment behind, as a crash would
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_EQ(WEXITSTATUS(status), 0);
  std::string msg;
  EXPECT_EQ(attach_error(spec_for(run), &msg), SegmentError::Code::kStale);
  EXPECT_NE(msg.find("stale"), std::string::npos) << msg;
  try {
    Segment::create(spec_for(run));
    FAIL() << "created over a stale segment";
  } catch (const SegmentError& e) {
    EXPECT_EQ(e.code, SegmentError::Code::kStale);
  }
  EXPECT_TRUE(Segment::remove(run, SegmentKind::kWeights));
  EXPECT_NO_THROW(Segment::create(spec_for(run)));
}

// A launch removes its run's stale segments whatever rank made them — the run's own, rank 1's, rank 12's — and
// leaves another run's whose id merely starts the same (…-r1x, …x-r1) and a live creator's. Before, only the exact
// id of this node's rank was removed, and another rank's GB-sized replay stayed in /dev/shm.
TEST_F(SegmentTest, ARunsStaleSegmentsOfEveryRankAreRemovedAndNoOtherRunsAre) {
  const std::vector<std::string> own = {run, run + "-r1", run + "-r12"}, other = {run + "-r1x", run + "x-r1"};
  const pid_t child = ::fork();
  if (child == 0) {
    try {
      for (const auto& id : own) Segment::create(spec_for(id)).mark_ready();
      for (const auto& id : other) Segment::create(spec_for(id)).mark_ready();
    } catch (...) {
      ::_exit(1);
    }
    ::_exit(0);
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_EQ(WEXITSTATUS(status), 0);
  Segment live = Segment::create(spec_for(run + "-r2"));  // a rank of this node still running
  live.mark_ready();
  std::set<std::string> removed;
  for (const auto& s : remove_stale_segments_of_run(run)) removed.insert(s.run_id);
  EXPECT_EQ(removed, std::set<std::string>(own.begin(), own.end()));
  for (const auto& id : other) {
    EXPECT_EQ(attach_error(spec_for(id)), SegmentError::Code::kStale) << id;
    EXPECT_TRUE(Segment::remove(id, SegmentKind::kWeights)) << id;
  }
  EXPECT_NO_THROW(Segment::attach(spec_for(run + "-r2"), Access::kReadOnly));
  Segment::remove(run + "-r2", SegmentKind::kWeights);
}

TEST_F(SegmentTest, ASecondCreateWhileTheCreatorLivesIsRefused) {
  Segment s = Segment::create(spec_for(run));
  s.mark_ready();
  try {
    Segment::create(spec_for(run));
    FAIL() << "second create succeeded";
  } catch (const SegmentError& e) {
    EXPECT_EQ(e.code, SegmentError::Code::kAlreadyExists);
    EXPECT_NE(std::string(e.what()).find("is alive"), std::string::npos);
  }
}

TEST_F(SegmentTest, AnUninitialisedSegmentIsNotReadyAndBadRunIdsAreRefused) {
  Segment s = Segment::create(spec_for(run));  // no mark_ready()
  EXPECT_EQ(attach_error(spec_for(run)), SegmentError::Code::kNotReady);
  EXPECT_THROW(Segment::name("bad/name", SegmentKind::kControl), SegmentError);
  EXPECT_THROW(Segment::name("", SegmentKind::kControl), SegmentError);
}

TEST_F(SegmentTest, ListRunsFindsThisRun) {
  Segment s = Segment::create(spec_for(run));
  const auto runs = list_runs();
  EXPECT_NE(std::find(runs.begin(), runs.end(), run), runs.end());
}

}  // namespace
}  // namespace rcac::ipc
