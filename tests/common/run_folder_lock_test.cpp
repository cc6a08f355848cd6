// run_folder_lock_test.cpp — the run folder's lock between real processes: a forked holder refuses a second taker,
// who is told the holder's pid, host and program; the lock goes with the holder's exit (never with a stale file);
// a holder that lets go inside the wait is waited for; the mount a path lives on is named.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <thread>

#include "common/run_folder_lock.h"

namespace rcac {
namespace {

namespace fs = std::filesystem;

std::string fresh_dir(const std::string& name) {
  const std::string d = ::testing::TempDir() + "/" + name + "-" + std::to_string(::getpid());
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// Forks a child that takes the lock, says so through a pipe, holds it hold_ms (or until killed) and exits.
pid_t hold_in_child(const std::string& dir, int hold_ms) {
  int p[2];
  if (pipe(p) != 0) return -1;
  const pid_t pid = fork();
  if (pid == 0) {
    close(p[0]);
    {
      RunFolderLock lock(dir, "holder-test");
      const char ok = 1;
      if (write(p[1], &ok, 1) != 1) _exit(3);
      std::this_thread::sleep_for(std::chrono::milliseconds(hold_ms));
    }
    _exit(0);
  }
  close(p[1]);
  char ok = 0;
  if (read(p[0], &ok, 1) != 1) ok = 0;
  close(p[0]);
  return ok ? pid : -1;
}

TEST(RunFolderLock, AHeldFolderIsRefusedNamingItsHolder) {
  const std::string d = fresh_dir("lock_held");
  const pid_t holder = hold_in_child(d, 60000);
  ASSERT_GT(holder, 0);
  char host[256] = {};
  gethostname(host, sizeof host - 1);
  try {
    RunFolderLock second(d, "second", 100);
    ADD_FAILURE() << "a second process took a held folder";
  } catch (const RunFolderBusy& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("pid " + std::to_string(holder) + " on host " + host + " (holder-test, since "),
              std::string::npos) << what;
  }
  kill(holder, SIGKILL);  // a holder killed outright: its lock goes with it, the file stays
  waitpid(holder, nullptr, 0);
  EXPECT_TRUE(fs::exists(RunFolderLock::file_of(d)));
  EXPECT_NO_THROW(RunFolderLock again(d, "after", 0));
}

TEST(RunFolderLock, AHolderThatLetsGoWithinTheWaitIsWaitedFor) {
  const std::string d = fresh_dir("lock_wait");
  const pid_t holder = hold_in_child(d, 300);
  ASSERT_GT(holder, 0);
  EXPECT_NO_THROW(RunFolderLock mine(d, "waiter", 5000));
  waitpid(holder, nullptr, 0);
}

TEST(RunFolderLock, OneProcessTakingItTwiceIsRefusedToo) {
  // flock belongs to the open file: a second RunFolderLock in the same process is a second holder, refused.
  const std::string d = fresh_dir("lock_twice");
  RunFolderLock first(d, "first");
  EXPECT_THROW(RunFolderLock(d, "second", 50), RunFolderBusy);
}

TEST(RunFolderLock, AnInheritedLockIsHeldUntilTheLastChildEnds) {
  // rcac-launch's children (learner, actors) hold the folder after the launcher itself is gone.
  const std::string d = fresh_dir("lock_inherit");
  const pid_t holder = fork();
  if (holder == 0) {
    auto* lock = new RunFolderLock(d, "launcher-test", 0, true);  // never released by this process: it just exits
    (void)lock;
    if (fork() == 0) {
      execl("/bin/sleep", "sleep", "1.5", static_cast<char*>(nullptr));
      _exit(127);
    }
    _exit(0);
  }
  waitpid(holder, nullptr, 0);  // the taker is gone; its exec'd child still runs
  EXPECT_THROW(RunFolderLock(d, "second", 0), RunFolderBusy);
  EXPECT_NO_THROW(RunFolderLock(d, "after", 5000));  // free once the child ends
  // Not inherited (rcac-train's): an exec'd child does not hold it.
  const std::string e = fresh_dir("lock_cloexec");
  const pid_t taker = fork();
  if (taker == 0) {
    auto* lock = new RunFolderLock(e, "train-test", 0, false);
    (void)lock;
    if (fork() == 0) {
      execl("/bin/sleep", "sleep", "1.5", static_cast<char*>(nullptr));
      _exit(127);
    }
    _exit(0);
  }
  waitpid(taker, nullptr, 0);
  EXPECT_NO_THROW(RunFolderLock(e, "after", 700));  // the fork holds it only until its exec, well inside the sleep
}

TEST(RunFolderLock, AFileSystemThatLocksOnEachHostAloneIsNamed) {
  EXPECT_EQ(node_local_flock_warning({"/home", "ext4", "rw,relatime,rw"}), "");
  EXPECT_EQ(node_local_flock_warning({"/shared", "nfs4", "rw,relatime,rw,vers=4.2,hard,proto=tcp"}), "");
  for (const char* opt : {"nolock", "local_lock=flock", "local_lock=all"}) {
    const std::string w = node_local_flock_warning({"/shared", "nfs", std::string("rw,vers=3,") + opt + ",hard"});
    EXPECT_NE(w.find("/shared, nfs"), std::string::npos) << opt;
    EXPECT_NE(w.find("on each host alone"), std::string::npos) << opt;
  }
  EXPECT_NE(node_local_flock_warning({"/lustre", "lustre", "rw,localflock"}), "");
  EXPECT_EQ(node_local_flock_warning({"/lustre", "lustre", "rw,flock"}), "");
}

TEST(RunFolderLock, AMissingFolderIsAClearError) {
  EXPECT_THROW(RunFolderLock("/nonexistent-rcac-folder/x", "p", 0), RunFolderLockError);
}

TEST(RunFolderLock, TheMountOfAPathIsNamedWithItsType) {
  EXPECT_EQ(mount_of("/proc/self/status"), "/proc (proc)");
  const std::string tmp = mount_of(::testing::TempDir());
  EXPECT_NE(tmp.find(" ("), std::string::npos) << tmp;
  EXPECT_EQ(tmp.find("?"), std::string::npos) << tmp;
}

}  // namespace
}  // namespace rcac
