// run_folder_lock.h — one process per run folder: an exclusive flock(2) on <dir>/run.lock, held for the life of the
// object (rcac-train and rcac-launch take it before they read or write anything of the folder), the holder's pid,
// host, program and start time written into the file for whoever is refused. Works across hosts where the file
// system carries flock (local disks; NFS emulates it with its lock daemon). Never deletes the lock file (a lock file
// removed while another process opens it is how two holders happen) and never waits long for a holder.
#pragma once

#include <stdexcept>
#include <string>

namespace rcac {

// Another process holds the folder; what() names it ("pid P on host H (rcac-train, since T)").
struct RunFolderBusy : std::runtime_error {
  using std::runtime_error::runtime_error;
};
// The lock could not be taken for another reason (a file system without flock: what() names its mount and type).
struct RunFolderLockError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class RunFolderLock {
 public:
  // Creates <dir>/run.lock if absent (dir must exist) and takes it, retrying for up to wait_ms while another process
  // holds it (a sweep's probe holds it for microseconds). Throws RunFolderBusy or RunFolderLockError.
  RunFolderLock(const std::string& dir, const std::string& program, int wait_ms = 2000);
  ~RunFolderLock();
  RunFolderLock(const RunFolderLock&) = delete;
  RunFolderLock& operator=(const RunFolderLock&) = delete;

  static std::string file_of(const std::string& dir) { return dir + "/run.lock"; }

 private:
  int fd_ = -1;
};

// The mount point and file system type holding path, from /proc/self/mountinfo ("?" where it cannot be told).
std::string mount_of(const std::string& path);

}  // namespace rcac
