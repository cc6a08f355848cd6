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
  // holds it (a sweep's probe holds it for microseconds). inherit: the processes this one starts (fork + exec) hold
  // it too, so that the folder stays held until the last of them has stopped writing into it (rcac-launch's
  // learner writes its final checkpoint after a killed launcher). Throws RunFolderBusy or RunFolderLockError.
  RunFolderLock(const std::string& dir, const std::string& program, int wait_ms = 2000, bool inherit = false);
  ~RunFolderLock();
  RunFolderLock(const RunFolderLock&) = delete;
  RunFolderLock& operator=(const RunFolderLock&) = delete;

  static std::string file_of(const std::string& dir) { return dir + "/run.lock"; }
  // Non-empty where the folder's file system takes flock on each host alone (NFS mounted nolock or
  // local_lock=flock|all, Lustre with localflock): the lock then keeps out a second process on this host only.
  const std::string& node_local_warning() const { return warning_; }

 private:
  int fd_ = -1;
  std::string warning_;
};

struct MountInfo {
  std::string point = "?", type = "?", options;  // options: the mount's and the file system's, comma-separated
};
// The mount holding path, from /proc/self/mountinfo.
MountInfo mount_info(const std::string& path);
// Its point and type, "/home (nfs4)".
std::string mount_of(const std::string& path);
// The warning node_local_warning() gives for a mount ("" where flock reaches every host that shares it).
std::string node_local_flock_warning(const MountInfo& m);

}  // namespace rcac
